#pragma once
// The differential-flatness map of the quadrotor (docs/controller.md §7.2; Mellinger & Kumar 2011,
// Faessler, Franchi & Scaramuzza 2018): from the desired specific thrust vector
//   a = p_d_ddot + g e3 (+ position feedback),  with its derivatives a_dot, a_ddot
// (the reference's jerk and snap), and the yaw psi_d with its derivatives, the attitude whose body
// z axis is a / |a|, in the Z-Y-X Euler angles the inner channels fly, and their first and second
// time derivatives; then the body rates and angular accelerations that go with them.
//
// With b = Rz(-psi) a (a seen in the yaw frame), R = Rz(psi) Ry(theta) Rx(phi) and R e3 = a / |a| give
//   theta = atan2(b1, b3),   phi = atan2(-b2, rho),   rho = sqrt(b1^2 + b3^2)
// and, differentiating Rz(-psi) (d/dt Rz(-psi) = -psi_dot [e3]x Rz(-psi)), with c = Rz(-psi) a_dot:
//   b_dot  = c - psi_dot e3 x b
//   b_ddot = Rz(-psi) a_ddot - psi_dot e3 x c - psi_ddot e3 x b - psi_dot e3 x b_dot
// The body rates are the inverse of the paper's eq. 4, Omega = W(eta) eta_dot, with
//   W = [1, 0, -s_theta; 0, c_phi, s_phi c_theta; 0, -s_phi, c_phi c_theta]
// and Omega_dot = W eta_ddot + W_dot eta_dot.
// Needs |a| > 0 and b3 != 0 (the outer loop floors a_z at 0.1 g); no branch on the scalar, so Jet
// derivatives flow through.
#include <Eigen/Core>
#include <cmath>

namespace quadtune {

template <typename T>
struct FlatAttitude {
  Eigen::Matrix<T, 3, 1> euler;        // phi, theta, psi [rad]
  Eigen::Matrix<T, 3, 1> euler_rate;   // their first derivatives [rad/s]
  Eigen::Matrix<T, 3, 1> euler_accel;  // and second [rad/s^2]
  Eigen::Matrix<T, 3, 3> R;            // R_d = Rz(psi) Ry(theta) Rx(phi), body to world
  Eigen::Matrix<T, 3, 1> body_rate;    // Omega_d, body frame [rad/s]
  Eigen::Matrix<T, 3, 1> body_accel;   // Omega_dot_d, body frame [rad/s^2]
};

// R = Rz(psi) Ry(theta) Rx(phi) of Z-Y-X Euler angles (roll, pitch, yaw).
template <typename T>
Eigen::Matrix<T, 3, 3> rotation_zyx(const Eigen::Matrix<T, 3, 1>& euler) {
  using std::cos;
  using std::sin;
  const T cf = cos(euler(0)), sf = sin(euler(0)), ct = cos(euler(1)), st = sin(euler(1));
  const T cp = cos(euler(2)), sp = sin(euler(2));
  Eigen::Matrix<T, 3, 3> R;
  R << cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf,  //
      sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf,   //
      -st, ct * sf, ct * cf;
  return R;
}

// Omega = W(eta) eta_dot: body rates from Z-Y-X Euler rates (the inverse of the paper's eq. 4).
template <typename T>
Eigen::Matrix<T, 3, 1> body_rates_from_euler(const Eigen::Matrix<T, 3, 1>& euler, const Eigen::Matrix<T, 3, 1>& rate) {
  using std::cos;
  using std::sin;
  const T cf = cos(euler(0)), sf = sin(euler(0)), ct = cos(euler(1)), st = sin(euler(1));
  return {rate(0) - st * rate(2), cf * rate(1) + sf * ct * rate(2), -sf * rate(1) + cf * ct * rate(2)};
}

namespace flatness_detail {

template <typename T>
Eigen::Matrix<T, 3, 1> e3_cross(const Eigen::Matrix<T, 3, 1>& v) {  // e3 x v
  return {-v(1), v(0), T(0.0)};
}

template <typename T>
Eigen::Matrix<T, 3, 1> rotate_minus_yaw(const T& c, const T& s, const Eigen::Matrix<T, 3, 1>& v) {  // Rz(-psi) v
  return {c * v(0) + s * v(1), -s * v(0) + c * v(1), v(2)};
}

// Omega_dot = W eta_ddot + W_dot eta_dot.
template <typename T>
Eigen::Matrix<T, 3, 1> body_accel_from_euler(const Eigen::Matrix<T, 3, 1>& eta, const Eigen::Matrix<T, 3, 1>& d,
                                             const Eigen::Matrix<T, 3, 1>& dd) {
  using std::cos;
  using std::sin;
  const T cf = cos(eta(0)), sf = sin(eta(0)), ct = cos(eta(1)), st = sin(eta(1));
  Eigen::Matrix<T, 3, 1> out = body_rates_from_euler<T>(eta, dd);
  out(0) += -ct * d(1) * d(2);
  out(1) += -sf * d(0) * d(1) + (cf * ct * d(0) - sf * st * d(1)) * d(2);
  out(2) += -cf * d(0) * d(1) + (-sf * ct * d(0) - cf * st * d(1)) * d(2);
  return out;
}

}  // namespace flatness_detail

// a, a_dot, a_ddot: the desired specific thrust vector (world, z up) [m/s^2] and its derivatives;
// yaw, yaw_rate, yaw_accel: psi_d and its derivatives.
template <typename T>
FlatAttitude<T> flat_attitude(const Eigen::Matrix<T, 3, 1>& a, const Eigen::Matrix<T, 3, 1>& a_dot,
                              const Eigen::Matrix<T, 3, 1>& a_ddot, const T& yaw, const T& yaw_rate,
                              const T& yaw_accel) {
  using std::atan2;
  using std::cos;
  using std::sin;
  using std::sqrt;
  using namespace flatness_detail;
  const T cy = cos(yaw), sy = sin(yaw);
  const Eigen::Matrix<T, 3, 1> b = rotate_minus_yaw(cy, sy, a);
  const Eigen::Matrix<T, 3, 1> c = rotate_minus_yaw(cy, sy, a_dot);
  const Eigen::Matrix<T, 3, 1> bd = c - yaw_rate * e3_cross(b);
  const Eigen::Matrix<T, 3, 1> bdd =
      rotate_minus_yaw(cy, sy, a_ddot) - yaw_rate * e3_cross(c) - yaw_accel * e3_cross(b) - yaw_rate * e3_cross(bd);

  FlatAttitude<T> out;
  // theta = atan2(b1, b3): theta_dot = N / D, N = b3 b1' - b1 b3', D = b1^2 + b3^2.
  const T D = b(0) * b(0) + b(2) * b(2);
  const T N = b(2) * bd(0) - b(0) * bd(2);
  const T N_dot = b(2) * bdd(0) - b(0) * bdd(2);
  const T D_dot = T(2.0) * (b(0) * bd(0) + b(2) * bd(2));
  // phi = atan2(-b2, rho): phi_dot = P / Q, P = b2 rho' - rho b2', Q = |b|^2.
  const T rho = sqrt(D);
  const T rho_dot = (b(0) * bd(0) + b(2) * bd(2)) / rho;
  const T rho_ddot = (bd(0) * bd(0) + b(0) * bdd(0) + bd(2) * bd(2) + b(2) * bdd(2)) / rho - rho_dot * rho_dot / rho;
  const T Q = D + b(1) * b(1);
  const T Q_dot = T(2.0) * b.dot(bd);
  const T P = b(1) * rho_dot - rho * bd(1);
  const T P_dot = b(1) * rho_ddot - rho * bdd(1);

  out.euler << atan2(-b(1), rho), atan2(b(0), b(2)), yaw;
  out.euler_rate << P / Q, N / D, yaw_rate;
  out.euler_accel << (P_dot * Q - P * Q_dot) / (Q * Q), (N_dot * D - N * D_dot) / (D * D), yaw_accel;
  out.R = rotation_zyx<T>(out.euler);
  out.body_rate = body_rates_from_euler<T>(out.euler, out.euler_rate);
  out.body_accel = body_accel_from_euler<T>(out.euler, out.euler_rate, out.euler_accel);
  return out;
}

}  // namespace quadtune
