#pragma once
// The gain set a closed-loop command flies on a problem, checked the same way by simulate and
// validate: its mode must be the problem's, and a gain set made for another airframe is flown
// with a warning.
#include <functional>
#include <string>

#include "quadtune/runtime/gain_set_file.hpp"
#include "quadtune/sim/problem.hpp"

namespace quadtune {

// Takes each warning of a run as it arises (the command prints it); null: quiet.
using WarningSink = std::function<void(const std::string&)>;

// `gains_file` empty: the problem's own starting gain set. Hands the problem's warnings (and a
// vehicle mismatch) to `warn`, then checks the mode (InputError naming the gain set file).
GainSet gains_to_fly(Problem& problem, const std::string& gains_file, const WarningSink& warn);

}  // namespace quadtune
