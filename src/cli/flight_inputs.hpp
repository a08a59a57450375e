#pragma once
// The gain set a closed-loop command flies on a problem, checked the same way by simulate and
// validate: its mode must be the problem's, and a gain set made for another airframe is flown
// with a warning.
#include <iostream>
#include <string>

#include "quadtune/core/strict_json.hpp"
#include "quadtune/runtime/gain_set_file.hpp"
#include "quadtune/sim/problem.hpp"

namespace quadtune::cli {

// `gains_file` empty: the problem's own starting gain set. Prints the problem's warnings (and a
// vehicle mismatch) on stderr unless quiet; the control rate of the flight becomes the gain set's.
inline GainSet gains_to_fly(Problem& problem, const std::string& gains_file, bool quiet) {
  const GainSet gains = gains_file.empty() ? problem.gain_set : load_gain_set(gains_file);
  if (!gains_file.empty()) {
    problem.warnings.clear();  // the problem's own gain set is not flown
    if (auto warning = vehicle_mismatch(problem, gains, gains_file)) problem.warnings.push_back(*warning);
  }
  if (!quiet)
    for (const std::string& w : problem.warnings) std::cerr << "quadtune: warning: " << w << "\n";
  if (gains.mode != problem.mode)
    throw InputError((gains_file.empty() ? problem.gain_set_file : gains_file) + ": /mode: the gain set is for " +
                     to_string(gains.mode) + " mode, the problem " + problem.file + " flies " +
                     to_string(problem.mode) + " mode");
  return gains;
}

}  // namespace quadtune::cli
