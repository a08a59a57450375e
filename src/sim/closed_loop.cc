#include "quadtune/sim/closed_loop.hpp"

#include "quadtune/runtime/flatness.hpp"

namespace quadtune {

RuleCheck CrashLimits::validate() const {
  if (auto v = check_number("max_tilt_rad", max_tilt_rad, kMaxTilt)) return v;
  if (ground_z_m)
    if (auto v = check_number("ground_z_m", *ground_z_m, kGround)) return v;
  return check_number("max_tracking_error_m", max_tracking_error_m, kMaxTrackingError);
}

PlantState<double> initial_state(const ClosedLoopSetup& setup) {
  const ReferenceSample<double> r = setup.reference->at(0.0);
  const PlantModel& m = *setup.true_plant;
  // Four equal rotor speeds for a thrust [N] on the true plant.
  const auto speeds_for = [&m](double thrust_N) {
    return Eigen::Vector4d::Constant(std::sqrt(thrust_N / (m.thrust_coefficient * m.motor_efficiency.sum())));
  };
  if (setup.start == FlightStart::at_rest) {
    const Eigen::Vector3d p0 = setup.mode == FlightMode::position ? Eigen::Vector3d(r.value.head<3>())
                                                                   : Eigen::Vector3d(0.0, 0.0, r.value(0));
    PlantState<double> x = state_at_rest<double>(p0, speeds_for(m.weight_N()));
    quaternion_WB(x) = quaternion_from_euler_zyx(0.0, 0.0, r.value(3));
    return x;
  }
  const Eigen::Vector3d e3(0.0, 0.0, 1.0);
  Eigen::Vector3d euler, body_rates;
  double thrust_N;
  PlantState<double> x;
  if (setup.mode == FlightMode::position) {
    const Eigen::Vector3d a = r.accel.head<3>() + m.gravity_mps2 * e3;
    const FlatAttitude<double> flat =
        flat_attitude<double>(a, r.jerk.head<3>(), r.snap.head<3>(), r.value(3), r.rate(3), r.accel(3));
    euler = flat.euler;
    body_rates = flat.body_rate;
    thrust_N = m.mass_kg * a.norm();
    x = state_at_rest<double>(r.value.head<3>(), speeds_for(thrust_N));
    velocity_W(x) = r.rate.head<3>();
  } else {
    euler = r.value.tail<3>();
    body_rates = body_rates_from_euler<double>(euler, r.rate.tail<3>());
    thrust_N = m.mass_kg * (m.gravity_mps2 + r.accel(0)) / (std::cos(euler(0)) * std::cos(euler(1)));
    if (!(thrust_N > 0.0))  // the problem loader refuses such a start (docs/plant.md §7)
      throw std::invalid_argument("initial_state: on_reference needs a positive thrust at t = 0, got " +
                                  std::to_string(thrust_N) + " N");
    x = state_at_rest<double>(Eigen::Vector3d(0.0, 0.0, r.value(0)), speeds_for(thrust_N));
    velocity_W(x) = Eigen::Vector3d(0.0, 0.0, r.rate(0));
  }
  quaternion_WB(x) = quaternion_from_euler_zyx(euler(0), euler(1), euler(2));
  rates_B(x) = body_rates;
  return x;
}

}  // namespace quadtune
