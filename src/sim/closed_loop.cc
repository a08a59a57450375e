#include "quadtune/sim/closed_loop.hpp"

namespace quadtune {

RuleCheck CrashLimits::validate() const {
  if (auto v = check_number("max_tilt_rad", max_tilt_rad, kMaxTilt)) return v;
  if (ground_z_m)
    if (auto v = check_number("ground_z_m", *ground_z_m, kGround)) return v;
  return check_number("max_tracking_error_m", max_tracking_error_m, kMaxTrackingError);
}

PlantState<double> initial_state(const ClosedLoopSetup& setup) {
  const ReferenceSample<double> r = setup.reference->at(0.0);
  Eigen::Vector3d p0;
  double yaw0;
  if (setup.mode == FlightMode::position) {
    p0 = r.value.head<3>();
    yaw0 = r.value(3);
  } else {
    p0 = Eigen::Vector3d(0.0, 0.0, r.value(0));
    yaw0 = r.value(3);
  }
  const PlantModel& m = *setup.true_plant;
  const double hover = std::sqrt(m.weight_N() / (m.thrust_coefficient * m.motor_efficiency.sum()));
  PlantState<double> x = state_at_rest<double>(p0, Eigen::Vector4d::Constant(hover));
  quaternion_WB(x) = quaternion_from_euler_zyx(0.0, 0.0, yaw0);
  return x;
}

}  // namespace quadtune
