#pragma once
#include <ceres/jet.h>

#include <algorithm>

#include "quadtune/tune/flight_cost_impl.hpp"
#include "quadtune/tune/jet_cost.hpp"

namespace quadtune {

template <int N>
FlightCost<double> jet_flight_cost(const CostContext& ctx, const Scenario& scenario, const SearchSpace& space,
                                   const double* theta, std::vector<double>& jacobian, int first_column) {
  using Jet = ceres::Jet<double, N>;
  const int n = space.size();
  const int columns = std::min(N, n - first_column);
  std::vector<Jet> theta_jet(static_cast<std::size_t>(n));
  for (int j = 0; j < n; ++j) {
    const bool seeded = j >= first_column && j < first_column + columns;
    theta_jet[static_cast<std::size_t>(j)] = seeded ? Jet(theta[j], j - first_column) : Jet(theta[j]);
  }
  const ControllerGains<Jet> gains = space.gains<Jet>(ctx.base->gains, theta_jet.data());
  const FlightCost<Jet> jet = flight_cost<Jet>(ctx, scenario, gains);
  FlightCost<double> out;
  out.terms = jet.terms;
  out.means = jet.means;
  out.crashed = jet.crashed;
  out.crash_time_s = jet.crash_time_s;
  const std::size_t m = jet.residuals.size();
  out.residuals.resize(m);
  jacobian.resize(m * static_cast<std::size_t>(n), 0.0);
  for (std::size_t i = 0; i < m; ++i) {
    out.residuals[i] = jet.residuals[i].a;
    for (int j = 0; j < columns; ++j)
      jacobian[i * static_cast<std::size_t>(n) + static_cast<std::size_t>(first_column + j)] = jet.residuals[i].v(j);
  }
  return out;
}

}  // namespace quadtune
