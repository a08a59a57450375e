#include "quadtune/tune/tuning_spec.hpp"

#include <nlopt.h>

#include "quadtune/io/scenario_json.hpp"

namespace quadtune {

std::string StageSpec::describe() const {
  if (kind == OptimizerKind::nlopt) return "nlopt " + algorithm;
  return std::string("ceres ") + (method == CeresMethod::levenberg_marquardt ? "levenberg_marquardt" : "dogleg") + " (" +
         (jacobian == CeresJacobian::jet ? "jet" : "numeric") + " jacobian)";
}

StageSpec read_stage(JsonReader& r) {
  StageSpec s;
  s.kind = r.choice("optimizer", {"nlopt", "ceres"}) == 0 ? OptimizerKind::nlopt : OptimizerKind::ceres;
  s.max_time_s = r.number("max_time_s", Range::positive(86400.0));
  if (s.kind == OptimizerKind::nlopt) {
    s.algorithm = r.string("algorithm");
    const nlopt_algorithm a = nlopt_algorithm_from_string(s.algorithm.c_str());
    if (static_cast<int>(a) < 0 || a >= NLOPT_NUM_ALGORITHMS)
      r.fail("algorithm", "\"" + s.algorithm + "\" is not an NLopt algorithm name (for example GN_CRS2_LM, LN_BOBYQA, LD_LBFGS)");
    if (s.algorithm.find("AUGLAG") != std::string::npos || s.algorithm.find("MLSL") != std::string::npos)
      r.fail("algorithm", "\"" + s.algorithm + "\" needs a local optimizer of its own, which quadtune does not configure: "
                          "use a pipeline stage per optimizer instead");
    s.max_evaluations = r.integer("max_evaluations", 1, 10000000);
    s.multistart = static_cast<int>(r.integer("multistart", 1, 1000));
    s.ftol_rel = r.number("ftol_rel", Range::closed(0.0, 1.0));
    s.xtol_rel = r.number("xtol_rel", Range::closed(0.0, 1.0));
  } else {
    s.method = r.choice("method", {"levenberg_marquardt", "dogleg"}) == 0 ? CeresMethod::levenberg_marquardt
                                                                           : CeresMethod::dogleg;
    s.jacobian = r.choice("jacobian", {"jet", "numeric"}) == 0 ? CeresJacobian::jet : CeresJacobian::numeric;
    s.max_iterations = static_cast<int>(r.integer("max_iterations", 1, 100000));
    s.function_tolerance = r.number("function_tolerance", Range::closed(0.0, 1.0));
  }
  r.finish();
  return s;
}

TuningSpec read_tuning_spec(const Problem& problem) {
  if (problem.tuning.is_null()) throw InputError(problem.file + ": /tuning: missing: this problem has no tuning section");
  JsonReader r(problem.tuning, problem.file, "/tuning");
  TuningSpec t;
  t.space = read_search_space(r, "search_space", problem.gain_set);
  if (t.space.size() > 32) r.fail("search_space", "at most 32 gains can be searched at once");

  JsonReader cost = r.object("cost");
  t.weights.tracking = cost.choice("tracking", {"ise", "itae"}) == 0 ? TrackingIntegral::ise : TrackingIntegral::itae;
  JsonReader weights = cost.object("weights");
  t.weights.track = weights.number("track", Range::non_negative(1e6));
  t.weights.effort = weights.number("effort", Range::non_negative(1e6));
  t.weights.chatter = weights.number("chatter", Range::non_negative(1e6));
  t.weights.saturation = weights.number("saturation", Range::non_negative(1e6));
  t.weights.crash = weights.number("crash", Range::positive(1e9));
  weights.finish();
  t.weights.window_ticks = static_cast<int>(cost.integer("window_ticks", 1, 100000));
  cost.finish();

  JsonReader training = r.object("training_scenarios");
  {
    JsonReader spec = training.object("scenario");
    t.training = read_scenario_spec(spec);
  }
  t.training_count = static_cast<int>(training.integer("count", 1, 1000));
  training.finish();

  JsonReader optimizer = r.object("optimizer");
  t.seed = static_cast<std::uint64_t>(optimizer.integer("seed", 0, 1L << 53));
  t.threads = static_cast<int>(optimizer.integer("threads", 1, 256));
  for (JsonReader stage : optimizer.objects("stages")) t.stages.push_back(read_stage(stage));
  if (t.stages.empty()) optimizer.fail("stages", "must list at least one optimizer stage");
  optimizer.finish();
  r.finish();
  return t;
}

}  // namespace quadtune
