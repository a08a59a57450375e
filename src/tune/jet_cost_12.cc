// ceres::Jet<double, 12> instantiation of the training-flight cost (tune/jet_cost.hpp).
#include "quadtune/tune/jet_cost_impl.hpp"

namespace quadtune {
template FlightCost<double> jet_flight_cost<12>(const CostContext&, const Scenario&, const SearchSpace&, const double*,
                                                std::vector<double>&, int);
}  // namespace quadtune
