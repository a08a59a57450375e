#pragma once
// NLopt algorithms by name, without ever holding an out-of-range nlopt_algorithm: NLopt's own
// nlopt_algorithm_from_string returns -1 for an unknown name, which is not a value of the enum
// (loading it is undefined behaviour; UBSan's enum check stops there: docs/testing.md §3.2).
#include <string>

namespace quadtune {

// The NLopt code of an algorithm name ("GN_CRS2_LM" -> NLOPT_GN_CRS2_LM), or -1 if it names none.
int nlopt_algorithm_code(const std::string& name);

// "Ceres 2.1.0, NLopt 2.7.1": the optimizer libraries built with (quadtune --version).
std::string optimizer_versions();

}  // namespace quadtune
