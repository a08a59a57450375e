#pragma once
// The warnings of a run, on stderr as "quadtune: warning: ..." (quadtune/workflow/flight_inputs.hpp).
#include <iostream>
#include <string>

#include "quadtune/workflow/flight_inputs.hpp"

namespace quadtune::cli {

// The sink that prints each warning, or none with `quiet`.
inline WarningSink stderr_warnings(bool quiet) {
  if (quiet) return nullptr;
  return [](const std::string& w) { std::cerr << "quadtune: warning: " << w << "\n"; };
}

}  // namespace quadtune::cli
