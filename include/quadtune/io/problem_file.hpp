#pragma once
// Problem files (problems/*.json, `quadtune.problem` version 1). Paths inside (airframe, gain set,
// CSV references) are relative to the problem file's directory. Every section is read strictly on
// every load, the tuning section included, whichever command asks. The format is documented in
// docs/formats.md and schemas/problem.schema.json (generated from problem_format()).
#include <optional>
#include <string>

#include "quadtune/core/json_format.hpp"
#include "quadtune/sim/problem.hpp"
#include "quadtune/tune/tuning_spec.hpp"

namespace quadtune {

inline constexpr int kProblemFormatVersion = 1;

// A problem with its tuning section, for the commands that tune.
struct TunableProblem {
  Problem problem;
  TuningSpec tuning;
  std::optional<ComparisonSpec> comparison;  // the "comparison" section, if the problem has one
};

// The format of a problem file: the loader's rules, and its schema (`quadtune schema --format problem`).
const ObjectFormat& problem_format();

// Reads and checks the whole file (its tuning section too, if it has one).
Problem load_problem(const std::string& path);
// The same, and the problem must have a tuning section.
TunableProblem load_tunable_problem(const std::string& path);

// Resolves `relative` against the directory of `file`.
std::string resolve_path(const std::string& file, const std::string& relative);

}  // namespace quadtune
