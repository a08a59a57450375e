#include "quadtune/tune/tuning_spec.hpp"

#include "quadtune/tune/nlopt_names.hpp"

namespace quadtune {

std::vector<Scenario> TuningSpec::training_scenarios() const {
  if (training_set) return training_set->scenarios;
  return realise_many(training, training_count);
}

std::string StageSpec::describe() const {
  if (kind == OptimizerKind::nlopt) return "nlopt " + algorithm;
  return std::string("ceres ") + (method == CeresMethod::levenberg_marquardt ? "levenberg_marquardt" : "dogleg") + " (" +
         (jacobian == CeresJacobian::jet ? "jet" : "numeric") + " jacobian" +
         (line_search == CeresLineSearch::quadratic   ? ", quadratic line search"
          : line_search == CeresLineSearch::bisection ? ", bisection line search"
                                                      : "") +
         ")";
}

RuleCheck StageSpec::validate() const {
  if (auto v = check_number("max_time_s", max_time_s, kMaxTime)) return v;
  if (kind == OptimizerKind::nlopt) {
    if (nlopt_algorithm_code(algorithm) < 0)
      return RuleViolation{"algorithm", "\"" + algorithm +
                                            "\" is not an NLopt algorithm name (for example GN_CRS2_LM, LN_BOBYQA, LD_LBFGS)"};
    if (algorithm.find("AUGLAG") != std::string::npos || algorithm.find("MLSL") != std::string::npos)
      return RuleViolation{"algorithm", "\"" + algorithm +
                                            "\" needs a local optimizer of its own, which quadtune does not configure: "
                                            "use a pipeline stage per optimizer instead"};
    if (auto v = check_integer("max_evaluations", max_evaluations, kMaxEvaluations)) return v;
    if (auto v = check_integer("multistart", multistart, kMultistart)) return v;
    if (auto v = check_number("ftol_rel", ftol_rel, kTolerance)) return v;
    return check_number("xtol_rel", xtol_rel, kTolerance);
  }
  if (auto v = check_integer("max_iterations", max_iterations, kMaxIterations)) return v;
  return check_number("function_tolerance", function_tolerance, kTolerance);
}

}  // namespace quadtune
