#include "quadtune/workflow/flight_inputs.hpp"

#include "quadtune/core/strict_json.hpp"

namespace quadtune {

GainSet gains_to_fly(Problem& problem, const std::string& gains_file, const WarningSink& warn) {
  const GainSet gains = gains_file.empty() ? problem.gain_set : load_gain_set(gains_file);
  if (!gains_file.empty()) {
    problem.warnings.clear();  // the problem's own gain set is not flown
    if (auto warning = vehicle_mismatch(problem, gains, gains_file)) problem.warnings.push_back(*warning);
  }
  if (warn)
    for (const std::string& w : problem.warnings) warn(w);
  if (gains.mode != problem.mode)
    throw InputError((gains_file.empty() ? problem.gain_set_file : gains_file) + ": /mode: the gain set is for " +
                     to_string(gains.mode) + " mode, the problem " + problem.file + " flies " +
                     to_string(problem.mode) + " mode");
  return gains;
}

}  // namespace quadtune
