// A Ceres stage: trust region (Levenberg-Marquardt or dogleg) on the flight residuals, within the
// box [0, 1]^n. The Jacobian comes from ceres::Jet through the templated plant, controller and RK4
// (one forward-mode pass over the whole flight per scenario), or from Ceres' central differences.
// With the Jet Jacobian, gains that start on a bound their gradient pushes against are held there
// (docs/cost.md §5.2).
#include <ceres/ceres.h>
#include <ceres/manifold.h>

#include <algorithm>
#include <cmath>

#include "quadtune/tune/tuner.hpp"

namespace quadtune {
namespace {

bool all_finite(const std::vector<double>& v) {
  return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
}

// All training scenarios' residuals as one residual block, so that each Evaluate is one
// evaluation of J (recorded in the history) and scenarios run in parallel on our threads.
class FlightResiduals final : public ceres::CostFunction {
 public:
  explicit FlightResiduals(TuningRun& run) : run_(run) {
    set_num_residuals(run.cost().scenario_count() * run.cost().residuals_per_scenario());
    mutable_parameter_block_sizes()->push_back(run.cost().dimension());
  }

  // The residuals and Jacobian at theta, as Evaluate asks for them, kept for Ceres' first
  // Evaluate at the same point (its iteration zero), which then flies nothing again.
  void evaluate_first(const std::vector<double>& theta, std::vector<double>& r, std::vector<double>& J) {
    run_.residuals(theta, true, r, J);
    first_theta_ = theta;
    first_r_ = r;
    first_J_ = J;
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    if (run_.interrupted()) return false;  // a signal: fly no more (StopWhenOutOfTime ends the solve)
    const int n = run_.cost().dimension();
    const bool want_jacobian = jacobians != nullptr && jacobians[0] != nullptr;
    std::vector<double> r, J;
    std::vector<double> theta(parameters[0], parameters[0] + n);
    if (!first_theta_.empty() && theta == first_theta_) {
      r = std::move(first_r_);
      J = std::move(first_J_);
    } else {
      run_.residuals(theta, want_jacobian, r, J);
    }
    first_theta_.clear();
    if (!all_finite(r)) {  // no cost to compare: a failed step, after which Ceres shrinks its region
      ++nonfinite_residuals;
      return false;
    }
    std::copy(r.begin(), r.end(), residuals);
    if (want_jacobian) {
      // A Jet Jacobian that overflowed (a flight that stays up while its derivatives diverge: they
      // pass 1e300, then become inf or NaN) gives no direction. Handed to Ceres, it would log the
      // whole block and end the solve with "Residual and Jacobian evaluation failed"; handed over
      // as zero, the gradient is zero and the stage ends at this point, which is recorded
      // (docs/formats.md §9: stop reason NONFINITE_JACOBIAN, count nonfinite_jacobians).
      if (!all_finite(J)) {
        ++nonfinite_jacobians;
        std::fill(J.begin(), J.end(), 0.0);
      }
      std::copy(J.begin(), J.end(), jacobians[0]);
    }
    return true;
  }

  mutable long nonfinite_jacobians = 0, nonfinite_residuals = 0;

 private:
  TuningRun& run_;
  mutable std::vector<double> first_theta_, first_r_, first_J_;
};

// The coordinates of theta (in [0, 1]) that sit on a bound with the gradient J^T r of
// 1/2 ||r||^2 pointing out of the box: the box's active constraints at theta.
std::vector<int> held_on_bounds(const std::vector<double>& theta, const std::vector<double>& r,
                                const std::vector<double>& J) {
  const std::size_t n = theta.size();
  std::vector<double> gradient(n, 0.0);
  for (std::size_t i = 0; i < r.size(); ++i)
    for (std::size_t j = 0; j < n; ++j) gradient[j] += J[i * n + j] * r[i];
  std::vector<int> held;
  for (std::size_t j = 0; j < n; ++j)
    if ((theta[j] <= 0.0 && gradient[j] > 0.0) || (theta[j] >= 1.0 && gradient[j] < 0.0))
      held.push_back(static_cast<int>(j));
  return held;
}

// The same residuals for Ceres' numeric differentiation.
struct NumericResiduals {
  TuningRun* run;
  bool operator()(double const* const* parameters, double* residuals) const {
    if (run->interrupted()) return false;
    std::vector<double> r, J;
    run->residuals(std::vector<double>(parameters[0], parameters[0] + run->cost().dimension()), false, r, J);
    std::copy(r.begin(), r.end(), residuals);
    return true;
  }
};

// The stage's time budget, decided by TuningRun::time_up (the same on every process of a job)
// rather than by Ceres' own clock, and a signal's request to stop (TuningRun::interrupted).
class StopWhenOutOfTime final : public ceres::IterationCallback {
 public:
  explicit StopWhenOutOfTime(const TuningRun& run) : run_(run) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary&) override {
    if (!run_.time_up() && !run_.interrupted()) return ceres::SOLVER_CONTINUE;
    stopped_ = true;
    return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
  }
  bool stopped() const { return stopped_; }

 private:
  const TuningRun& run_;
  bool stopped_ = false;
};

}  // namespace

StageResult run_ceres_stage(TuningRun& run, const StageSpec& spec) {
  const TuningCost& cost = run.cost();
  const int n = cost.dimension();
  std::vector<double> x = run.best_theta();
  ceres::Problem::Options problem_options;
  ceres::Problem problem(problem_options);
  FlightResiduals* jet = nullptr;  // owned by the problem
  std::vector<int> held;
  if (spec.jacobian == CeresJacobian::jet) {
    jet = new FlightResiduals(run);
    problem.AddResidualBlock(jet, nullptr, x.data());
    // Ceres' trust-region step ignores the bounds, and the projected line search it then runs
    // along it (on every step of a bounded problem) cannot find a decrease once the step's
    // components that leave the box are cut off: a gain on a bound its gradient pushes against
    // spoils every step (docs/cost.md §5.2). Such gains are held where they are.
    std::vector<double> r, J;
    jet->evaluate_first(x, r, J);
    if (!run.interrupted() && all_finite(r) && all_finite(J)) held = held_on_bounds(x, r, J);
    if (static_cast<int>(held.size()) == n) {
      StageResult result;
      result.optimizer = spec.describe();
      result.held_on_bounds = held;
      result.stop_reason = "ALL_ON_BOUNDS: every searched gain sits on a bound its gradient pushes against (the box's "
                           "optimality conditions hold): nothing to move";
      return result;
    }
    if (!held.empty()) problem.SetManifold(x.data(), new ceres::SubsetManifold(n, held));
  } else {
    auto* f = new ceres::DynamicNumericDiffCostFunction<NumericResiduals, ceres::CENTRAL>(new NumericResiduals{&run});
    f->AddParameterBlock(n);
    f->SetNumResiduals(cost.scenario_count() * cost.residuals_per_scenario());
    problem.AddResidualBlock(f, nullptr, x.data());
  }
  for (int j = 0; j < n; ++j) {
    problem.SetParameterLowerBound(x.data(), j, 0.0);
    problem.SetParameterUpperBound(x.data(), j, 1.0);
  }
  ceres::Solver::Options options;
  options.trust_region_strategy_type =
      spec.method == CeresMethod::levenberg_marquardt ? ceres::LEVENBERG_MARQUARDT : ceres::DOGLEG;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = spec.max_iterations;
  StopWhenOutOfTime out_of_time(run);
  options.callbacks.push_back(&out_of_time);
  options.function_tolerance = spec.function_tolerance;
  // docs/cost.md §5.2: Ceres' Armijo search asks for the slope at its trial points only when cubic.
  if (spec.line_search == CeresLineSearch::quadratic) options.line_search_interpolation_type = ceres::QUADRATIC;
  if (spec.line_search == CeresLineSearch::bisection) options.line_search_interpolation_type = ceres::BISECTION;
  options.num_threads = 1;  // scenarios already run on our own threads
  options.logging_type = ceres::SILENT;
  options.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  StageResult result;
  result.optimizer = spec.describe();
  result.held_on_bounds = held;
  result.nonfinite_jacobians = jet ? jet->nonfinite_jacobians : 0;
  result.failed_steps = jet ? jet->nonfinite_residuals : 0;
  result.stop_reason =
      run.interrupted()          ? kInterrupted
      : out_of_time.stopped()    ? "MAXTIME_REACHED: the stage's max_time_s"
      : result.nonfinite_jacobians ? "NONFINITE_JACOBIAN: the Jet Jacobian at the last accepted point was not finite "
                                     "(its flight's derivatives overflowed); the stage ended there"
                                   : ceres::TerminationTypeToString(summary.termination_type) + std::string(": ") + summary.message;
  return result;
}

}  // namespace quadtune
