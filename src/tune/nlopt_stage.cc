// An NLopt stage: any algorithm by name on the box [0, 1]^n, with evaluation and time budgets,
// tolerances, an explicit seed and multistart. LD_* algorithms get the exact Jet gradient.
#include <nlopt.hpp>

#include <algorithm>
#include <cmath>
#include <exception>
#include <random>

#include "quadtune/tune/nlopt_names.hpp"
#include "quadtune/tune/tuner.hpp"

namespace quadtune {
namespace {

struct Trampoline {
  TuningRun* run = nullptr;
  nlopt::opt* opt = nullptr;
  bool out_of_time = false;
  // A stop asked for by time or a signal. NLopt's CRS2 does not look at force_stop inside its initial
  // population (crs/crs.c crs_init), so every point it asks for after the stop is answered at once
  // with HUGE_VAL, which cannot become its best, and nothing is flown or recorded.
  bool stopped = false;
  // The stage's evaluation budget is ours too: NLopt's maxeval lets some algorithms overrun it
  // (CRS2 by up to 10 %, LBFGS by 1-2 in the shipped runs), which would break the equal budget of a
  // comparison. After the evaluation that reaches it, NLopt is stopped; an algorithm that asks
  // again before it looks at the stop (LBFGS inside its line search) is not flown: it gets the last
  // value and a zero gradient, and nothing is recorded.
  long stage_budget = 0;
  bool at_budget = false;
  double last_cost = 0.0;
  // An exception of our own from an evaluation (a journal that does not match, a failed flight):
  // NLopt is stopped and it is thrown again after optimize, never taken for the optimizer's verdict.
  std::exception_ptr error;
};

double objective(const std::vector<double>& x, std::vector<double>& grad, void* data) {
  Trampoline& t = *static_cast<Trampoline*>(data);
  const bool gradient = !grad.empty();  // derivative-free algorithms pass an empty vector (NLopt's C++ API)
  if (t.stopped) {
    std::fill(grad.begin(), grad.end(), 0.0);
    return HUGE_VAL;
  }
  if (t.at_budget) {
    std::fill(grad.begin(), grad.end(), 0.0);
    return t.last_cost;
  }
  Evaluation e;
  try {
    e = t.run->evaluate(x, gradient);
  } catch (...) {
    t.error = std::current_exception();
    t.opt->force_stop();
    return 0.0;
  }
  if (gradient) grad = e.gradient;
  // The time budget is ours, not NLopt's maxtime: every process of a job must stop at the same
  // evaluation (TuningRun::time_up).
  if (t.run->time_up()) {
    t.out_of_time = t.stopped = true;
    t.opt->force_stop();
  }
  t.last_cost = e.cost;
  if (t.run->stage_evaluations() >= t.stage_budget) {
    t.at_budget = true;
    t.opt->force_stop();
  }
  if (t.run->interrupted()) {  // a signal (TuningRun::interrupted)
    t.stopped = true;
    t.opt->force_stop();
  }
  return e.cost;
}

}  // namespace

StageResult run_nlopt_stage(TuningRun& run, const StageSpec& spec, std::uint64_t seed) {
  const int n = run.cost().dimension();
  const int algorithm = nlopt_algorithm_code(spec.algorithm);  // validated: StageSpec::validate
  StageResult result;
  result.optimizer = spec.describe();
  nlopt::srand(static_cast<unsigned long>(seed));  // process-global in NLopt: stages run one at a time
  std::mt19937_64 rng(seed);
  Trampoline trampoline;
  trampoline.run = &run;
  trampoline.stage_budget = spec.max_evaluations;
  for (int start = 0; start < spec.multistart; ++start) {
    const long budget = spec.max_evaluations - run.stage_evaluations();
    if (budget <= 0 || run.time_up() || run.interrupted()) break;
    nlopt::opt opt(static_cast<nlopt::algorithm>(algorithm), static_cast<unsigned>(n));
    trampoline.opt = &opt;
    opt.set_lower_bounds(std::vector<double>(static_cast<std::size_t>(n), 0.0));
    opt.set_upper_bounds(std::vector<double>(static_cast<std::size_t>(n), 1.0));
    opt.set_min_objective(objective, &trampoline);
    opt.set_maxeval(static_cast<int>(budget));
    opt.set_ftol_rel(spec.ftol_rel);
    opt.set_xtol_rel(spec.xtol_rel);
    std::vector<double> x = run.best_theta();
    if (start > 0)  // further starts: uniform in the box, from the stage's seed
      for (double& v : x) v = static_cast<double>(rng() >> 11) * 0x1.0p-53;
    double value = 0.0;
    try {
      const nlopt::result code = opt.optimize(x, value);
      // A stop NLopt did not look at (CRS2's population then ends on NLopt's own maxeval).
      result.stop_reason = run.interrupted()         ? kInterrupted
                           : trampoline.out_of_time ? "MAXTIME_REACHED"
                           : trampoline.at_budget   ? "MAXEVAL_REACHED"
                                                    : nlopt_result_to_string(static_cast<nlopt_result>(code));
    } catch (const nlopt::roundoff_limited&) {
      result.stop_reason = "ROUNDOFF_LIMITED";
    } catch (const nlopt::forced_stop&) {
      result.stop_reason = run.interrupted()         ? kInterrupted
                           : trampoline.out_of_time ? "MAXTIME_REACHED"
                           : trampoline.at_budget   ? "MAXEVAL_REACHED"
                                                    : "FORCED_STOP";
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("NLopt " + spec.algorithm + " refused the problem: " + e.what() +
                                  " (algorithms that need a local optimizer or constraints are not supported)");
    } catch (const std::runtime_error&) {
      if (trampoline.error) std::rethrow_exception(trampoline.error);
      if (trampoline.at_budget && opt.last_optimize_result() == nlopt::FAILURE) {  // stopped by our budget
        result.stop_reason = "MAXEVAL_REACHED";
        continue;
      }
      // NLOPT_FAILURE: the algorithm gave up (LD_LBFGS when its line search finds no descent at the
      // roundoff level of a flight's cost). The best point so far is recorded; the pipeline goes on.
      // Anything else (an exception of our own from the objective) is not the optimizer's verdict.
      if (opt.last_optimize_result() != nlopt::FAILURE) throw;
      result.stop_reason = "FAILURE (the algorithm gave up; best point kept)";
    }
    if (trampoline.error) std::rethrow_exception(trampoline.error);
  }
  return result;
}

}  // namespace quadtune
