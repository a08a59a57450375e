#pragma once
// Position mode's outer loop (docs/controller.md §7): desired accelerations, with d = drag_ff the
// airframe's horizontal linear drag over its mass (the drag of the reference velocity fed forward:
// Faessler, Franchi & Scaramuzza 2018),
//   a_x = x_d_ddot + d x_d_dot - kp e_x - kd e_x_dot,  a_y likewise,  a_z = max(z_d_ddot + g + d z_d_dot, 0.1 g)
// give the thrust direction; with yaw psi_d (Z-Y-X Euler angles, R e3 = a / |a|):
//   theta_cmd = atan2(a_x cos psi + a_y sin psi, a_z),  phi_cmd = asin((a_x sin psi - a_y cos psi) / |a|)
// both limited to +-tilt_max. The inner roll and pitch channels get phi_d, theta_d with their first
// and second derivatives from one of two paths:
//   step()       references without derivatives beyond the acceleration (waypoints, CSV; §7.1): a
//                second-order command filter on the whole command,
//                r_ddot = omega^2 (r_cmd - r) - 2 zeta omega r_dot   (semi-implicit Euler per tick)
//   step_flat()  references smooth to snap (ReferenceSample::flat; §7.2): the reference's own
//                attitude and its derivatives from the flatness map (flatness.hpp, with the jerk and
//                snap), plus the feedback's correction (the command minus that attitude) through the
//                same filter, so that the reference part has no lag and the feedback part keeps
//                derivatives consistent with its angle.
#include <Eigen/Core>
#include <cmath>

#include "quadtune/runtime/flatness.hpp"
#include "quadtune/runtime/gains.hpp"

namespace quadtune {

template <typename T>
struct AttitudeCommand {
  Eigen::Matrix<T, 2, 1> angle = Eigen::Matrix<T, 2, 1>::Zero();  // roll, pitch
  Eigen::Matrix<T, 2, 1> rate = Eigen::Matrix<T, 2, 1>::Zero();
  Eigen::Matrix<T, 2, 1> accel = Eigen::Matrix<T, 2, 1>::Zero();
};

template <typename T>
class CommandFilteredOuterLoop {
 public:
  explicit CommandFilteredOuterLoop(double dt, double gravity) : dt_(dt), g_(gravity) {}

  void reset() { first_ = true; }

  // e, e_dot: horizontal position and velocity errors; vel_d, accel_d: reference velocities and
  // accelerations x, y, z. The command filter's output (§7.1).
  AttitudeCommand<T> step(const OuterLoopGains<T>& k, const Eigen::Matrix<T, 2, 1>& e,
                          const Eigen::Matrix<T, 2, 1>& e_dot, const Eigen::Matrix<T, 3, 1>& vel_d,
                          const Eigen::Matrix<T, 3, 1>& accel_d, const T& yaw) {
    return filter(k, tilt_command(k, desired_acceleration(k, e, e_dot, vel_d, accel_d), yaw));
  }

  // The flat-output feedforward (§7.2): with a_ref = p_d_ddot + d p_d_dot + g e3 (z at least 0.1 g;
  // no feedback) and its derivatives jerk_d + d p_d_ddot and snap_d + d jerk_d, the flatness map gives the reference attitude
  // (phi_r, theta_r) and its first two derivatives; the correction delta = (phi_cmd, theta_cmd) -
  // (phi_r, theta_r) goes through the command filter; the result is their sum. An angle beyond
  // tilt_max is held on the limit with zero rate and acceleration.
  AttitudeCommand<T> step_flat(const OuterLoopGains<T>& k, const Eigen::Matrix<T, 2, 1>& e,
                               const Eigen::Matrix<T, 2, 1>& e_dot, const Eigen::Matrix<T, 3, 1>& vel_d,
                               const Eigen::Matrix<T, 3, 1>& accel_d, const Eigen::Matrix<T, 3, 1>& jerk_d,
                               const Eigen::Matrix<T, 3, 1>& snap_d, const T& yaw, const T& yaw_rate,
                               const T& yaw_accel) {
    using namespace outer_gain;
    const Eigen::Matrix<T, 2, 1> zero = Eigen::Matrix<T, 2, 1>::Zero();
    const Eigen::Matrix<T, 3, 1> a_ref = desired_acceleration(k, zero, zero, vel_d, accel_d);
    const Eigen::Matrix<T, 3, 1> a_ref_dot = jerk_d + k(drag_ff) * accel_d, a_ref_ddot = snap_d + k(drag_ff) * jerk_d;
    const FlatAttitude<T> ref = flat_attitude<T>(a_ref, a_ref_dot, a_ref_ddot, yaw, yaw_rate, yaw_accel);
    const Eigen::Matrix<T, 2, 1> ref_angle = ref.euler.template head<2>();
    const Eigen::Matrix<T, 2, 1> cmd = tilt_command(k, desired_acceleration(k, e, e_dot, vel_d, accel_d), yaw);
    const AttitudeCommand<T> delta = filter(k, cmd - ref_angle);
    AttitudeCommand<T> out;
    for (int i = 0; i < 2; ++i) {
      out.angle(i) = ref.euler(i) + delta.angle(i);
      out.rate(i) = ref.euler_rate(i) + delta.rate(i);
      out.accel(i) = ref.euler_accel(i) + delta.accel(i);
      if (out.angle(i) >= k(tilt_max) || out.angle(i) <= -k(tilt_max)) {  // on or beyond the limit
        out.angle(i) = clamp_value(out.angle(i), -k(tilt_max), k(tilt_max));
        out.rate(i) = T(0.0);
        out.accel(i) = T(0.0);
      }
    }
    return out;
  }

  // a = [x_d_ddot + d x_d_dot - kp e_x - kd e_x_dot, y likewise, max(z_d_ddot + g + d z_d_dot, 0.1 g)]
  // [m/s^2], d = drag_ff. With d = 0 (no drag model) the same bits as without the term.
  Eigen::Matrix<T, 3, 1> desired_acceleration(const OuterLoopGains<T>& k, const Eigen::Matrix<T, 2, 1>& e,
                                              const Eigen::Matrix<T, 2, 1>& e_dot, const Eigen::Matrix<T, 3, 1>& vel_d,
                                              const Eigen::Matrix<T, 3, 1>& accel_d) const {
    using namespace outer_gain;
    const Eigen::Matrix<T, 3, 1> a_d = accel_d + k(drag_ff) * vel_d;
    Eigen::Matrix<T, 3, 1> a(a_d(0) - k(kp) * e(0) - k(kd) * e_dot(0), a_d(1) - k(kp) * e(1) - k(kd) * e_dot(1),
                             a_d(2) + T(g_));
    if (a(2) < T(0.1 * g_)) a(2) = T(0.1 * g_);  // never command a thrust pointing down
    return a;
  }

 private:
  // (phi_cmd, theta_cmd) of R e3 = a / |a| at yaw psi, each clamped to +-tilt_max.
  static Eigen::Matrix<T, 2, 1> tilt_command(const OuterLoopGains<T>& k, const Eigen::Matrix<T, 3, 1>& a, const T& yaw) {
    using namespace outer_gain;
    using std::asin;
    using std::atan2;
    using std::cos;
    using std::sin;
    using std::sqrt;
    const T norm = sqrt(a(0) * a(0) + a(1) * a(1) + a(2) * a(2));
    const T cy = cos(yaw), sy = sin(yaw);
    Eigen::Matrix<T, 2, 1> cmd(asin(clamp_value((a(0) * sy - a(1) * cy) / norm, T(-1.0), T(1.0))),
                               atan2(a(0) * cy + a(1) * sy, a(2)));
    for (int i = 0; i < 2; ++i) cmd(i) = clamp_value(cmd(i), -k(tilt_max), k(tilt_max));
    return cmd;
  }

  // One tick of the second-order command filter on `cmd` (§7.1); the first tick starts on cmd at rest.
  AttitudeCommand<T> filter(const OuterLoopGains<T>& k, const Eigen::Matrix<T, 2, 1>& cmd) {
    using namespace outer_gain;
    if (first_) {
      out_.angle = cmd;
      out_.rate.setZero();
      out_.accel.setZero();
      first_ = false;
      return out_;
    }
    const T w = k(filter_omega), z = k(filter_zeta);
    out_.accel = w * w * (cmd - out_.angle) - T(2.0) * z * w * out_.rate;
    out_.rate += T(dt_) * out_.accel;
    out_.angle += T(dt_) * out_.rate;
    return out_;
  }

  double dt_, g_;
  bool first_ = true;
  AttitudeCommand<T> out_;  // the filter's state
};

}  // namespace quadtune
