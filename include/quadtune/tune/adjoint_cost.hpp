#pragma once
// The exact gradient of a training flight's cost J_s = 1/2 ||r_s||^2 with respect to the search
// coordinates theta in reverse mode (tune/reverse_mode.hpp): the flight is flown once in double,
// then again segment by segment in reverse::Var, recorded, and backward sweeps give dJ_s/dtheta for
// all n gains at once (docs/cost.md §5.3). The gradient-only stages use it beyond kReverseModeAboveGains
// gains; Ceres and the sensitivity report, which need the residuals' whole Jacobian, keep
// forward-mode Jets (tune/jet_cost.hpp).
#include <vector>

#include "quadtune/tune/flight_cost.hpp"
#include "quadtune/tune/search_space.hpp"

namespace quadtune {

// The gradient-only stages take the Jet gradient up to this many gains and reverse mode beyond: the
// measured crossover (bench_tune GradientAtGains, one thread, default problem, medians of five in
// each of two runs: Jets 139 and 132 ms at 20 gains, 145 and 143 at 24 (a 16-wide and an 8-wide
// flight, as at 21 to 23); reverse mode 136 and 137, 141 and 133 ms).
inline constexpr int kReverseModeAboveGains = 20;

// Which segments' operands are checked for a scalar that a visit_state leaves out
// (docs/cost.md §5.3): the flight's first and last, or (the tests) every one, which costs 6 % more.
enum class OperandCheck { first_and_last_segments, every_segment };

// gradient: space.size() entries, d(1/2 sum_i r_i^2)/dtheta over this flight's residuals. The
// returned cost is flight_cost<double>'s, bit for bit.
FlightCost<double> flight_cost_with_gradient(const CostContext& ctx, const Scenario& scenario, const SearchSpace& space,
                                             const double* theta, std::vector<double>& gradient,
                                             OperandCheck check = OperandCheck::first_and_last_segments);

}  // namespace quadtune
