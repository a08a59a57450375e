#pragma once
// A problem's "tuning" section: what to search, what it costs, on which training scenarios, and
// the optimizer pipeline (io/tuning_json.hpp reads it; docs/formats.md).
#include <string>
#include <vector>

#include "quadtune/sim/scenario.hpp"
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

  // max_time_s in (0, 86400]; NLopt: an algorithm name NLopt knows that needs no local optimizer of
  // its own, max_evaluations in [1, 1e7], multistart in [1, 1000], ftol_rel and xtol_rel in [0, 1];
  // Ceres: max_iterations in [1, 1e5], function_tolerance in [0, 1].
  RuleCheck validate() const;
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

}  // namespace quadtune
