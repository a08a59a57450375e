#pragma once
// The tuning objective J(theta) = sum_s w_s J_s(theta) over S training scenarios with fixed seeds
// (common random numbers): their mean (w_s = 1/S), CVaR or worst case (tune/risk_measure.hpp),
// evaluated in parallel across threads. Scenario results are summed in
// scenario order, so the value does not depend on the thread count. A diverging candidate crashes,
// ends its flight early and returns its finite crash penalty: no NaN reaches an optimizer.
// Under `mpirun -n K quadtune tune` the scenarios are also spread over the job's processes
// (tune/process_group.hpp); every process still sees every scenario's result.
#include <functional>
#include <vector>

#include "quadtune/tune/flight_cost.hpp"
#include "quadtune/tune/process_group.hpp"
#include "quadtune/tune/tuning_spec.hpp"

namespace quadtune {

struct Evaluation {
  double cost = 0.0;
  CostTerms terms;  // weighted over the scenarios (averaged for the mean)
  int crashed = 0;  // scenarios that crashed
  std::vector<double> gradient;  // dJ/dtheta when asked for
};

class TuningCost {
 public:
  // group: the processes of a multi-process job (null: this process alone). It must outlive the cost.
  TuningCost(const Problem& problem, const TuningSpec& spec, int threads, const ProcessGroup* group = nullptr);

  int dimension() const { return spec_.space.size(); }
  int scenario_count() const { return static_cast<int>(scenarios_.size()); }
  const CostContext& context() const { return context_; }
  const std::vector<Scenario>& scenarios() const { return scenarios_; }
  const SearchSpace& space() const { return spec_.space; }
  const std::vector<double>& start() const { return start_; }

  // J and, with gradient = true, its exact derivative: one Jet flight per scenario (forward mode;
  // beyond kMaxJetGains searched gains one per kMaxJetGains columns, tune/jet_cost.hpp).
  Evaluation evaluate(const std::vector<double>& theta, bool gradient) const;
  // J of a complete set of gains (a committed or exported gain set), without the theta map.
  Evaluation evaluate_gains(const ControllerGains<double>& gains) const;
  // All scenarios' residuals (in parallel), each scaled by sqrt(w_s) so that 1/2 sum_s ||r_s||^2 = J
  // (terms by w_s), and their row-major Jacobians with respect to theta (one per scenario) when
  // jacobians is not null.
  std::vector<FlightCost<double>> all_residuals(const double* theta, std::vector<std::vector<double>>* jacobians) const;
  // Sums scenario results in scenario order into one evaluation.
  Evaluation combine(const std::vector<FlightCost<double>>& results,
                     const std::vector<std::vector<double>>* jacobians) const;
  int residuals_per_scenario() const { return context_.residual_count(); }

  int threads() const { return threads_; }
  const ProcessGroup& group() const { return *group_; }

 private:
  // A candidate that breaks a rule between gains (the loader's rules: Gamma dt (1 + sigma) < 2, ...)
  // is not flown: each scenario costs the largest crash penalty, with a zero gradient.
  bool breaks_a_gain_rule(const double* theta) const;
  FlightCost<double> rule_penalty() const;
  // One scenario's flight, unweighted; a crashed flight's Jacobian is zero.
  FlightCost<double> scenario_flight(int s, const double* theta, std::vector<double>* jacobian) const;
  // Scales each scenario's residuals and Jacobian by sqrt(w_s) and its terms by w_s (the aggregate's
  // weights of the scenarios' J_s).
  void weigh(std::vector<FlightCost<double>>& results, std::vector<std::vector<double>>* jacobians) const;
  // body(s) for this process's scenarios (s mod K = rank), on this process's threads.
  void for_my_scenarios(const std::function<void(int)>& body) const;
  // Hands every process the other processes' entries of results (and jacobians when not null).
  void exchange(std::vector<FlightCost<double>>& results, std::vector<std::vector<double>>* jacobians) const;

  const Problem& problem_;
  TuningSpec spec_;
  int threads_;
  const ProcessGroup* group_;
  std::vector<Scenario> scenarios_;
  CostContext context_;
  std::vector<double> start_;
};

}  // namespace quadtune
