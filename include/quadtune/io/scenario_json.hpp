#pragma once
// A scenario spec (strict, core/strict_json.hpp; its format table is scenario_format()); every key
// is required:
//   {"name": "gusty", "seed": 1, "mass_error": 0.1, "inertia_error": 0.1,
//    "disturbances": [{"type": "bounded_channel", "bound": [dz, droll, dpitch, dyaw],
//                      "frequency_radps": [w_min, w_max]}]}
// seed: a JSON integer in [0, 2^53]; mass_error, inertia_error in [0, 0.9]; bound (z in m/s^2,
// the angles in rad/s^2) each in [0, 1000]; frequencies in (0, 1000] with w_min <= w_max.
// "disturbances" may be empty. The meaning of each value is in sim/scenario.hpp.
#include "quadtune/core/json_format.hpp"
#include "quadtune/core/strict_json.hpp"
#include "quadtune/sim/scenario.hpp"

namespace quadtune {

inline constexpr long kMaxScenarioSeed = 1L << 53;  // every JSON reader keeps it exact

// The format of a scenario object (core/json_format.hpp), named "scenario" in the schemas.
const FormatPtr& scenario_format();
// {"scenario": SPEC, "count": n} with n in [1, max_count]: the validation set's and the training
// scenarios' form.
FormatPtr scenario_samples_format(long max_count);

// `reader` is the scenario object itself, read with scenario_format() (bound or not); calls
// finish() on it.
ScenarioSpec read_scenario_spec(JsonReader& reader);

// The Monte Carlo samples under `key` of `reader`, whose format table gives `key` the format
// scenario_samples_format(max_count).
std::pair<ScenarioSpec, int> read_scenario_samples(JsonReader& reader, const std::string& key);

// The drawn values of a realised scenario (scales, each disturbance's c, w, p, bound), for reports
// and replay; a Monte Carlo sample also records its base seed and index.
nlohmann::json scenario_to_json(const Scenario& scenario);

}  // namespace quadtune
