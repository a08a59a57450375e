#pragma once
// Exact derivatives of a training flight's residuals with respect to the search coordinates theta:
// the whole flight (plant, controller, RK4) runs once in ceres::Jet<double, N>, forward mode, with
// N the smallest supported size >= the number of searched gains, up to kMaxJetGains (one pass
// over the flight; beyond, one pass per kMaxJetGains columns: docs/cost.md §5).
// Ceres stays out of this header; each N is instantiated in its own translation unit.
#include <vector>

#include "quadtune/tune/flight_cost.hpp"

namespace quadtune {

inline constexpr int kJetSizes[] = {4, 8, 12, 16};
// The widest Jet: more gains take one flight per 16 columns. A 32-wide Jet cost 16 plain
// evaluations at 24 and 32 gains, 16-column blocks 7.5 and 9.3 (docs/performance.md §1).
inline constexpr int kMaxJetGains = 16;

// residuals: residual_count(); jacobian: residual_count() x space.size(), row-major. More than
// kMaxJetGains gains take one Jet flight per kMaxJetGains columns, the last as narrow as it can be.
FlightCost<double> flight_cost_with_jacobian(const CostContext& ctx, const Scenario& scenario, const SearchSpace& space,
                                             const double* theta, std::vector<double>& jacobian);

// Columns first_column .. first_column + N - 1 (those that exist) of the Jacobian; the others of a
// jacobian already residual_count() x space.size() are left as they are.
template <int N>
FlightCost<double> jet_flight_cost(const CostContext& ctx, const Scenario& scenario, const SearchSpace& space,
                                   const double* theta, std::vector<double>& jacobian, int first_column);

}  // namespace quadtune
