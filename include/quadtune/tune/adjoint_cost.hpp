#pragma once
// The exact gradient of a training flight's cost J_s = 1/2 ||r_s||^2 with respect to the search
// coordinates theta in reverse mode (tune/reverse_mode.hpp): the flight is flown in reverse::Var,
// once unrecorded and then again segment by segment, recorded, and backward sweeps give
// dJ_s/dtheta for all n gains at once (docs/cost.md §5.3). The gradient-only stages use it beyond kReverseModeAboveGains
// gains; Ceres and the sensitivity report, which need the residuals' whole Jacobian, keep
// forward-mode Jets (tune/jet_cost.hpp).
#include <vector>

#include "quadtune/tune/flight_cost.hpp"
#include "quadtune/tune/search_space.hpp"

namespace quadtune {

// The gradient-only stages take the Jet gradient up to this many gains and reverse mode beyond: the
// measured crossover (bench_tune GradientAtGains, one thread, default problem, two runs: Jets in
// 16-column blocks 228 and 244 ms at 40 gains, 239 and 259 at 44, 263 and 283 at 48; reverse mode
// 259 and 277, 254 and 277, 257 and 274 ms).
inline constexpr int kReverseModeAboveGains = 44;

// gradient: space.size() entries, d(1/2 sum_i r_i^2)/dtheta over this flight's residuals.
FlightCost<double> flight_cost_with_gradient(const CostContext& ctx, const Scenario& scenario, const SearchSpace& space,
                                             const double* theta, std::vector<double>& gradient);

}  // namespace quadtune
