#pragma once
// A problem: what to fly and how (one airframe, a starting gain set, a reference, the flight's
// timing, integrator and crash limits, the scenario `quadtune simulate` flies, and the validation
// set). io/problem_file.hpp reads it from a `quadtune.problem` file (docs/formats.md).
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "quadtune/plant/airframe.hpp"
#include "quadtune/plant/integrator.hpp"
#include "quadtune/runtime/gains.hpp"
#include "quadtune/sim/closed_loop.hpp"
#include "quadtune/sim/reference.hpp"
#include "quadtune/sim/requirements.hpp"
#include "quadtune/sim/scenario.hpp"

namespace quadtune {

// The validation set and its requirements (`quadtune validate` consumes them): Monte Carlo
// samples of a scenario spec, and requirements on their flight metrics (sim/requirements.hpp).
struct ValidationSpec {
  ScenarioSpec scenario;  // sample i: Scenario::realise_sample(scenario, i)
  int count = 0;
  std::vector<Requirement> requirements;
};

struct Problem {
  std::string file;
  std::string sha256;  // of the file's bytes: provenance of everything produced from it
  std::string name;
  std::string description;
  std::string airframe_file;
  Airframe airframe;
  std::string gain_set_file;
  GainSet gain_set;  // the starting gain set
  FlightMode mode = FlightMode::attitude;
  std::shared_ptr<const Reference> reference;
  FlightTiming timing;
  IntegratorOptions integrator;
  CrashLimits limits;
  FlightStart start = FlightStart::at_rest;  // flight.start (docs/plant.md §7)
  ScenarioSpec scenario;  // the flight `quadtune simulate` flies
  std::optional<ValidationSpec> validation;  // the "validation" section, if the problem has one
  std::vector<std::string> warnings;          // legitimate but suspicious choices, for the user
};

// A warning when `gains` were made for another vehicle than the problem's airframe. A mass or
// inertia mismatch is a legitimate robustness case; a different airframe is likely a mistake.
std::optional<std::string> vehicle_mismatch(const Problem& problem, const GainSet& gains, const std::string& gains_file);

// The switching-gain sufficient condition of docs/controller.md §8.2, per channel, for smc (K) and
// nntsmc (L_max) in attitude mode:
//   gain > c_true,max delta + |dc|_max max_t |x_d_ddot - f_nom|
// c_nom the channel's mass or moment of inertia (the problem's airframe), c_true,max = c_nom (1 + e)
// and |dc|_max = c_nom e with e the scenario's mass or inertia error, delta the sum of its
// bounded_channel bounds, x_d_ddot the reference's acceleration over the flight's ticks, f_nom = -g
// in z and 0 in the angles (the gyroscopic terms are left out). One message per channel that breaks
// it; none for the other controllers, and none in position mode (the channels' references come from
// the outer loop, so their acceleration is not known before the flight).
std::vector<std::string> switching_gain_shortfalls(const Problem& problem, const GainSet& gains,
                                                   const std::string& gains_file);

}  // namespace quadtune
