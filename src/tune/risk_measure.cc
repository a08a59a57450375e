#include "quadtune/tune/risk_measure.hpp"

#include <algorithm>
#include <numeric>

namespace quadtune {

std::vector<double> CostAggregate::weights(const std::vector<double>& costs) const {
  const std::size_t S = costs.size();
  std::vector<double> w(S, 0.0);
  if (S == 0) return w;
  if (measure == RiskMeasure::mean) {
    std::fill(w.begin(), w.end(), 1.0 / static_cast<double>(S));
    return w;
  }
  std::vector<std::size_t> order(S);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return costs[a] > costs[b]; });
  const double m = measure == RiskMeasure::worst ? 1.0 : (1.0 - alpha) * static_cast<double>(S);
  for (std::size_t k = 0; k < S; ++k) w[order[k]] = std::clamp(m - static_cast<double>(k), 0.0, 1.0) / m;
  return w;
}

double CostAggregate::of(const std::vector<double>& costs) const {
  const std::vector<double> w = weights(costs);
  double sum = 0.0;
  for (std::size_t s = 0; s < costs.size(); ++s) sum += w[s] * costs[s];
  return sum;
}

}  // namespace quadtune
