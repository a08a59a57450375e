#pragma once
// Problem files (problems/*.json, `quadtune.problem` version 1): what to fly and how. Paths inside
// (airframe, gain set, CSV references) are relative to the problem file's directory.
// The format is documented in docs/formats.md and schemas/problem.schema.json.
#include <memory>
#include <optional>
#include <utility>
#include <nlohmann/json.hpp>
#include <string>

#include "quadtune/plant/airframe.hpp"
#include "quadtune/runtime/gains.hpp"
#include "quadtune/sim/closed_loop.hpp"
#include "quadtune/sim/integrator.hpp"
#include "quadtune/sim/reference.hpp"
#include "quadtune/sim/scenario.hpp"

namespace quadtune {

inline constexpr int kProblemFormatVersion = 1;

// The validation set and its requirements (`quadtune validate`, the next issue, consumes them):
// Monte Carlo samples of a scenario spec, and limits on the flight metrics of every sample.
struct ValidationSpec {
  ScenarioSpec scenario;  // sample i: Scenario::realise_sample(scenario, i)
  int count = 0;
  std::vector<std::pair<std::string, double>> max_rms_error;  // channel (metrics name) -> limit
  double max_position_rms_error_m = 0.0;
  double max_saturation_time_s = 0.0;
  int max_crashed_scenarios = 0;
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
  ScenarioSpec scenario;  // the flight `quadtune simulate` flies
  // The "tuning" section, read strictly by the tune layer (tune/tuning_spec.hpp); null if absent.
  nlohmann::json tuning;
  std::optional<ValidationSpec> validation;  // the "validation" section, if the problem has one
};

Problem load_problem(const std::string& path);

// Resolves `relative` against the directory of `file`.
std::string resolve_path(const std::string& file, const std::string& relative);

}  // namespace quadtune
