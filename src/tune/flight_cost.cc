#include "quadtune/tune/flight_cost_impl.hpp"

namespace quadtune {

template FlightCost<double> flight_cost(const CostContext&, const Scenario&, const ControllerGains<double>&);

CostTerms& CostTerms::operator+=(const CostTerms& o) {
  track += o.track;
  effort += o.effort;
  chatter += o.chatter;
  saturation += o.saturation;
  crash += o.crash;
  return *this;
}

CostTerms CostTerms::scaled(double s) const { return {track * s, effort * s, chatter * s, saturation * s, crash * s}; }

RuleCheck CostWeights::validate() const {
  if (auto v = check_number("track", track, kWeight)) return v;
  if (auto v = check_number("effort", effort, kWeight)) return v;
  if (auto v = check_number("chatter", chatter, kWeight)) return v;
  if (auto v = check_number("saturation", saturation, kWeight)) return v;
  if (auto v = check_number("crash", crash, kCrashWeight)) return v;
  return check_integer("window_ticks", window_ticks, kWindowTicks);
}

CostNormalisers normalisers_from(const std::vector<FlightMeans>& start, const VehicleParameters& nominal) {
  FlightMeans mean;
  for (const FlightMeans& m : start) {
    mean.track += m.track / static_cast<double>(start.size());
    mean.effort += m.effort / static_cast<double>(start.size());
    mean.chatter += m.chatter / static_cast<double>(start.size());
  }
  CostNormalisers n;
  const Eigen::Vector4d c = nominal.nominal_c();
  for (int i = 0; i < 4; ++i) {
    // ISE floors: (1 mm)^2 or (1 mrad)^2 (x, y, z in metres; roll, pitch, yaw in radians).
    const double floor_track = 1e-6;
    const double floor_effort = i == 0 ? std::pow(0.01 * nominal.weight_N(), 2) : std::pow(0.01 * c(i), 2);
    n.track(i) = std::max(mean.track(i), floor_track);
    n.effort(i) = std::max(mean.effort(i), floor_effort);
  }
  n.chatter = std::max(mean.chatter, 1e-4);
  return n;
}

}  // namespace quadtune
