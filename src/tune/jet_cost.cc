#include "quadtune/tune/jet_cost.hpp"

#include <stdexcept>

namespace quadtune {

FlightCost<double> flight_cost_with_jacobian(const CostContext& ctx, const Scenario& scenario, const SearchSpace& space,
                                             const double* theta, std::vector<double>& jacobian) {
#if QUADTUNE_JET_AVX2
  // The Jet units were compiled with AVX2 (src/CMakeLists.txt): refuse before executing any of it.
  if (!__builtin_cpu_supports("avx2"))
    throw std::runtime_error(
        "this quadtune was built with QUADTUNE_JET_AVX2=ON and this CPU has no AVX2: the exact gradient cannot run "
        "here; rebuild with cmake -DQUADTUNE_JET_AVX2=OFF (the results are the same bits, about 2x slower)");
#endif
  const int n = space.size();
  jacobian.clear();
  // Columns first .. n - 1 in one block (the narrowest Jet that holds them) or, beyond
  // kMaxJetGains of them, the next kMaxJetGains: every flight computes the same residuals.
  FlightCost<double> out;
  for (int first = 0; first < n; first += kMaxJetGains) {
    const int columns = n - first;
    if (columns <= 4) out = jet_flight_cost<4>(ctx, scenario, space, theta, jacobian, first);
    else if (columns <= 8) out = jet_flight_cost<8>(ctx, scenario, space, theta, jacobian, first);
    else if (columns <= 12) out = jet_flight_cost<12>(ctx, scenario, space, theta, jacobian, first);
    else out = jet_flight_cost<16>(ctx, scenario, space, theta, jacobian, first);
  }
  return out;
}

}  // namespace quadtune
