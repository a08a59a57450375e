#pragma once
// A problem's "tuning" section: what to search, what it costs, on which training scenarios, and
// the optimizer pipeline (io/tuning_json.hpp reads it; docs/formats.md).
#include <optional>
#include <string>
#include <vector>

#include "quadtune/sim/scenario.hpp"
#include "quadtune/tune/flight_cost.hpp"
#include "quadtune/tune/risk_measure.hpp"
#include "quadtune/tune/search_space.hpp"

namespace quadtune {

enum class OptimizerKind { nlopt, ceres };
enum class CeresMethod { levenberg_marquardt, dogleg };
enum class CeresJacobian { jet, numeric };
// How Ceres' projected line search (run on every trust-region step of a bounded problem) picks its
// trial steps: cubic interpolation (Ceres' default) needs the slope, so every trial costs a Jacobian;
// quadratic interpolation and bisection need values only, so every trial is a plain evaluation
// (docs/cost.md §5.2).
enum class CeresLineSearch { cubic, quadratic, bisection };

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
  CeresLineSearch line_search = CeresLineSearch::cubic;
  // both
  double max_time_s = 60.0;

  std::string describe() const;  // "nlopt GN_CRS2_LM" or "ceres levenberg_marquardt (jet)"

  // The rules of validate(), which the problem file's format states too (io/tuning_json.cc). NLopt
  // also needs an algorithm name it knows that needs no local optimizer of its own.
  static inline const Range kMaxTime = Range::positive(86400.0);
  static constexpr IntegerRange kMaxEvaluations{1, 10000000};
  static constexpr IntegerRange kMultistart{1, 1000};
  static inline const Range kTolerance = Range::closed(0.0, 1.0);  // ftol_rel, xtol_rel, function_tolerance
  static constexpr IntegerRange kMaxIterations{1, 100000};
  RuleCheck validate() const;
};

// Training scenarios drawn from one or more disturbance sets (docs/formats.md §2.5): held-out draws
// of their generators (io/disturbance_set.hpp, DrawPool::training), never one of the scenarios
// `validate --set` flies, so that a verdict on a set is taken on scenarios the tuner never saw.
// Drawn when the problem is read (io/tuning_json.cc): scenario i is draw i / S of set i mod S.
struct TrainingSetFile {
  std::string file;    // resolved against the problem file
  std::string sha256;  // of the set file's bytes
  std::string name;
};
struct TrainingSet {
  std::vector<TrainingSetFile> sets;
  std::vector<Scenario> scenarios;
};

// Which starting flights the cost's own normalisers come from (docs/cost.md §3): the training
// scenarios' (their mean), or the nominal scenario's alone, which no training set changes.
enum class NormaliserFlights { training_scenarios, nominal_scenario };

struct TuningSpec {
  SearchSpace space;
  CostWeights weights;
  // cost.normalisers: shared physical normalisers (docs/cost.md §3.1); absent: the starting gains'
  // own means, over the flights `normalisers_from` names (docs/cost.md §3).
  std::optional<CostNormalisers> normalisers;
  NormaliserFlights normalisers_from = NormaliserFlights::training_scenarios;
  CostAggregate aggregate;  // cost.aggregate: how the scenarios' J_s make J (docs/cost.md §5.3)
  ScenarioSpec training;  // sample i: Scenario::realise_sample(training, i); unused with training_set
  int training_count = 1;
  std::optional<TrainingSet> training_set;  // "training_scenarios": {"set" or "sets": ..., "count": ...}
  std::uint64_t seed = 1;
  int threads = 1;
  std::vector<StageSpec> stages;

  // The training_count training scenarios: the set's, or the samples of `training`.
  std::vector<Scenario> training_scenarios() const;
};

// A problem's optional "comparison" section (quadtune compare, docs/formats.md §2.8): the other
// controllers tuned on the same problem, each from its documented starting gains and search space
// (the problem's own controller uses its gain_set and tuning section), and the window over which
// the metrics are reported beside the whole flight.
struct ComparedController {
  std::string gain_set_file;  // resolved against the problem file
  GainSet gain_set;
  SearchSpace space;
};

struct ComparisonSpec {
  double window_start_s = 1.0;  // metrics are also reported over t >= this
  std::vector<ComparedController> controllers;
};

}  // namespace quadtune
