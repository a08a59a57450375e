#pragma once
// Position mode's outer loop (docs/controller.md §7): desired accelerations
//   a_x = x_d_ddot - kp e_x - kd e_x_dot,  a_y likewise,  a_z = z_d_ddot + g
// give the thrust direction; with yaw psi_d (Z-Y-X Euler angles, R e3 = a / |a|):
//   theta_d = atan2(a_x cos psi + a_y sin psi, a_z),  phi_d = asin((a_x sin psi - a_y cos psi) / |a|)
// both limited to +-tilt_max, then a second-order command filter
//   r_ddot = omega^2 (r_cmd - r) - 2 zeta omega r_dot   (semi-implicit Euler per tick)
// supplies phi_d, theta_d and their first and second derivatives to the inner loop.
#include <Eigen/Core>
#include <cmath>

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

  // e, e_dot: horizontal position and velocity errors; accel_d: reference accelerations x, y, z.
  AttitudeCommand<T> step(const OuterLoopGains<T>& k, const Eigen::Matrix<T, 2, 1>& e,
                          const Eigen::Matrix<T, 2, 1>& e_dot, const Eigen::Matrix<T, 3, 1>& accel_d,
                          const T& yaw) {
    using namespace outer_gain;
    using std::asin;
    using std::atan2;
    using std::cos;
    using std::sin;
    using std::sqrt;
    const T ax = accel_d(0) - k(kp) * e(0) - k(kd) * e_dot(0);
    const T ay = accel_d(1) - k(kp) * e(1) - k(kd) * e_dot(1);
    T az = accel_d(2) + T(g_);
    if (az < T(0.1 * g_)) az = T(0.1 * g_);  // never command a thrust pointing down
    const T norm = sqrt(ax * ax + ay * ay + az * az);
    const T cy = cos(yaw), sy = sin(yaw);
    Eigen::Matrix<T, 2, 1> cmd(asin(clamp_value((ax * sy - ay * cy) / norm, T(-1.0), T(1.0))),
                               atan2(ax * cy + ay * sy, az));
    for (int i = 0; i < 2; ++i) cmd(i) = clamp_value(cmd(i), -k(tilt_max), k(tilt_max));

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

 private:
  double dt_, g_;
  bool first_ = true;
  AttitudeCommand<T> out_;
};

}  // namespace quadtune
