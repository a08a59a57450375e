#pragma once
// A problem's "tuning" section: what to search, what it costs, on which training scenarios, and
// the optimizer pipeline (docs/formats.md).
#include <string>
#include <vector>

#include "quadtune/io/problem_file.hpp"
#include "quadtune/tune/flight_cost.hpp"
#include "quadtune/tune/search_space.hpp"

namespace quadtune {

enum class OptimizerKind { nlopt, ceres };
enum class CeresMethod { levenberg_marquardt, dogleg };
enum class CeresJacobian { jet, numeric };

struct StageSpec {
  OptimizerKind kind = OptimizerKind::nlopt;
  // NLopt
  std::string algorithm = "GN_CRS2_LM";  // any NLopt name: GN_*, LN_*, LD_* (fed the exact gradient)
  long max_evaluations = 200;
  int multistart = 1;                     // local algorithms: further random starts
  double ftol_rel = 1e-6;
  double xtol_rel = 1e-6;
  // Ceres
  CeresMethod method = CeresMethod::levenberg_marquardt;
  CeresJacobian jacobian = CeresJacobian::jet;
  int max_iterations = 20;
  double function_tolerance = 1e-8;
  // both
  double max_time_s = 60.0;

  std::string describe() const;  // "nlopt GN_CRS2_LM" or "ceres levenberg_marquardt (jet)"
};

struct TuningSpec {
  SearchSpace space;
  CostWeights weights;
  ScenarioSpec training;  // sample i: Scenario::realise_sample(training, i)
  int training_count = 1;
  std::uint64_t seed = 1;
  int threads = 1;
  std::vector<StageSpec> stages;
};

// Reads problem.tuning strictly (errors name the problem file and the JSON path).
TuningSpec read_tuning_spec(const Problem& problem);

StageSpec read_stage(JsonReader& r);

}  // namespace quadtune
