#pragma once
// Exact derivatives of a training flight's residuals with respect to the search coordinates theta:
// the whole flight (plant, controller, RK4) runs once in ceres::Jet<double, N>, forward mode, with
// N the smallest supported size >= the number of searched gains (one pass over the flight: docs/cost.md §5).
// Ceres stays out of this header; each N is instantiated in its own translation unit.
#include <vector>

#include "quadtune/tune/flight_cost.hpp"

namespace quadtune {

inline constexpr int kJetSizes[] = {4, 8, 12, 16, 32};
inline constexpr int kMaxJetGains = 32;  // beyond it the gradient-only stages use reverse mode

// residuals: residual_count(); jacobian: residual_count() x space.size(), row-major.
FlightCost<double> flight_cost_with_jacobian(const CostContext& ctx, const Scenario& scenario, const SearchSpace& space,
                                             const double* theta, std::vector<double>& jacobian);

template <int N>
FlightCost<double> jet_flight_cost(const CostContext& ctx, const Scenario& scenario, const SearchSpace& space,
                                   const double* theta, std::vector<double>& jacobian);

}  // namespace quadtune
