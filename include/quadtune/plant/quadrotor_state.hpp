#pragma once
// The plant state: 17 numbers in one fixed-size vector so integrators treat it as a flat ODE state.
//   p_W   position, world frame (z up)            [m]       indices 0..2
//   v_W   velocity, world frame                    [m/s]     3..5
//   q_WB  attitude, unit quaternion (w, x, y, z)   body->world 6..9
//   w_B   body rates                               [rad/s]   10..12
//   Omega rotor speeds                             [rad/s]   13..16
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

namespace quadtune {

inline constexpr int kStateSize = 17;

template <typename T>
using PlantState = Eigen::Matrix<T, kStateSize, 1>;
template <typename T>
using Vec3 = Eigen::Matrix<T, 3, 1>;
template <typename T>
using Vec4 = Eigen::Matrix<T, 4, 1>;
template <typename T>
using Mat3 = Eigen::Matrix<T, 3, 3>;

namespace state_index {
inline constexpr int p = 0, v = 3, q = 6, w = 10, rotor = 13;
}

template <typename Derived>
auto position_W(Eigen::MatrixBase<Derived>& x) { return x.template segment<3>(state_index::p); }
template <typename Derived>
auto position_W(const Eigen::MatrixBase<Derived>& x) { return x.template segment<3>(state_index::p); }
template <typename Derived>
auto velocity_W(Eigen::MatrixBase<Derived>& x) { return x.template segment<3>(state_index::v); }
template <typename Derived>
auto velocity_W(const Eigen::MatrixBase<Derived>& x) { return x.template segment<3>(state_index::v); }
template <typename Derived>
auto quaternion_WB(Eigen::MatrixBase<Derived>& x) { return x.template segment<4>(state_index::q); }
template <typename Derived>
auto quaternion_WB(const Eigen::MatrixBase<Derived>& x) { return x.template segment<4>(state_index::q); }
template <typename Derived>
auto rates_B(Eigen::MatrixBase<Derived>& x) { return x.template segment<3>(state_index::w); }
template <typename Derived>
auto rates_B(const Eigen::MatrixBase<Derived>& x) { return x.template segment<3>(state_index::w); }
template <typename Derived>
auto rotor_speeds(Eigen::MatrixBase<Derived>& x) { return x.template segment<4>(state_index::rotor); }
template <typename Derived>
auto rotor_speeds(const Eigen::MatrixBase<Derived>& x) { return x.template segment<4>(state_index::rotor); }

// A state at rest at p_W with identity attitude and the given rotor speeds.
template <typename T>
PlantState<T> state_at_rest(const Vec3<T>& p_W, const Vec4<T>& rotor_speeds_radps) {
  PlantState<T> x = PlantState<T>::Zero();
  position_W(x) = p_W;
  x(state_index::q) = T(1.0);
  rotor_speeds(x) = rotor_speeds_radps;
  return x;
}

// R_WB from the unit quaternion (w, x, y, z).
template <typename T>
Mat3<T> rotation_WB(const Vec4<T>& q) {
  const T w = q(0), x = q(1), y = q(2), z = q(3);
  Mat3<T> R;
  R << T(1.0) - T(2.0) * (y * y + z * z), T(2.0) * (x * y - w * z), T(2.0) * (x * z + w * y),
       T(2.0) * (x * y + w * z), T(1.0) - T(2.0) * (x * x + z * z), T(2.0) * (y * z - w * x),
       T(2.0) * (x * z - w * y), T(2.0) * (y * z + w * x), T(1.0) - T(2.0) * (x * x + y * y);
  return R;
}

// Z-Y-X Euler angles (roll phi, pitch theta, yaw psi) of R_WB = Rz(psi) Ry(theta) Rx(phi).
// Output only: they are singular at theta = +-90 deg.
template <typename T>
Vec3<T> euler_zyx(const Mat3<T>& R) {
  using std::asin;
  using std::atan2;
  T s = -R(2, 0);
  if (s > T(1.0)) s = T(1.0);
  if (s < T(-1.0)) s = T(-1.0);
  return Vec3<T>(atan2(R(2, 1), R(2, 2)), asin(s), atan2(R(1, 0), R(0, 0)));
}

// The Euler angles eta = (phi, theta, psi) of the attitude q (euler_zyx) and their rates of the
// body rates w, eta_dot = K(eta) w (paper eq. 4):
//   phi_dot = w_x + sin(phi) tan(theta) w_y + cos(phi) tan(theta) w_z
//   theta_dot = cos(phi) w_y - sin(phi) w_z
//   psi_dot = (sin(phi) w_y + cos(phi) w_z) / cos(theta)
template <typename T>
Vec3<T> euler_rates_of_body_rates(const Vec3<T>& euler, const Vec3<T>& w) {
  using std::cos;
  using std::sin;
  using std::tan;
  const T sphi = sin(euler(0)), cphi = cos(euler(0));
  const T ctheta = cos(euler(1)), ttheta = tan(euler(1));
  Vec3<T> euler_rate;
  euler_rate(0) = w(0) + sphi * ttheta * w(1) + cphi * ttheta * w(2);
  euler_rate(1) = cphi * w(1) - sphi * w(2);
  euler_rate(2) = (sphi * w(1) + cphi * w(2)) / ctheta;
  return euler_rate;
}

template <typename T>
void euler_attitude(const Vec4<T>& q, const Vec3<T>& w, Vec3<T>& euler, Vec3<T>& euler_rate) {
  euler = euler_zyx<T>(rotation_WB<T>(q));
  euler_rate = euler_rates_of_body_rates<T>(euler, w);
}

// Unit quaternion (w, x, y, z) of R = Rz(psi) Ry(theta) Rx(phi).
template <typename T>
Vec4<T> quaternion_from_euler_zyx(const T& phi, const T& theta, const T& psi) {
  using std::cos;
  using std::sin;
  const T cr = cos(phi / T(2.0)), sr = sin(phi / T(2.0));
  const T cp = cos(theta / T(2.0)), sp = sin(theta / T(2.0));
  const T cy = cos(psi / T(2.0)), sy = sin(psi / T(2.0));
  return Vec4<T>(cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
                 cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy);
}

}  // namespace quadtune
