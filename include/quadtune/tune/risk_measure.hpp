#pragma once
// How the training scenarios' costs J_s combine into the tuning objective J (docs/cost.md §5.3):
// their mean, CVaR_alpha (the mean of the worst (1 - alpha) share of the scenarios) or the worst
// one. Each is J = sum_s w_s J_s with weights w_s >= 0 that sum to 1 and are constant between the
// points where the order of the J_s changes, so dJ/dtheta = sum_s w_s dJ_s/dtheta there: the
// stages' gradients and Ceres' residuals (scaled by sqrt(w_s)) stay exact.
#include <vector>

namespace quadtune {

enum class RiskMeasure { mean, cvar, worst };

struct CostAggregate {
  RiskMeasure measure = RiskMeasure::mean;
  double alpha = 0.0;  // cvar: the share of the best scenarios left out, 0 <= alpha < 1

  // The weight of each scenario given the scenarios' costs (in scenario order). CVaR over S
  // scenarios: m = (1 - alpha) S, the k-th costliest (ties: the lower index first) weighs
  // clamp(m - (k - 1), 0, 1) / m (Rockafellar and Uryasev's discrete CVaR); worst: 1 for the
  // costliest, 0 elsewhere; mean: 1 / S.
  std::vector<double> weights(const std::vector<double>& costs) const;
  double of(const std::vector<double>& costs) const;  // sum_s w_s J_s
};

}  // namespace quadtune
