// One step of the geometric SE(3) baseline (runtime/se3_law.hpp, docs/controller.md §8.1; Lee, Leok &
// McClamroch 2010) computed by hand and compared with the runtime to 1e-12 (and, where the desired
// rotation's rates come in, to central differences of a rotation built by hand). The hand arithmetic
// builds rotations with Eigen::AngleAxis and skew matrices from cross products; it calls none of
// the runtime's helpers (rotation_zyx, body_rates_from_euler, flat_attitude, vee, hat).
#include <gtest/gtest.h>

#include <cmath>

#include <cstdio>
#include <Eigen/Geometry>

#include "quadtune/runtime/mixer.hpp"
#include "quadtune/runtime/se3_law.hpp"

namespace quadtune {
namespace {

using Eigen::AngleAxisd;
using Eigen::Matrix3d;
using Eigen::Vector3d;

Matrix3d zyx(double roll, double pitch, double yaw) {
  return (AngleAxisd(yaw, Vector3d::UnitZ()) * AngleAxisd(pitch, Vector3d::UnitY()) * AngleAxisd(roll, Vector3d::UnitX()))
      .toRotationMatrix();
}
Matrix3d skew(const Vector3d& v) {  // skew(v) w = v x w, column by column
  Matrix3d S;
  for (int i = 0; i < 3; ++i) S.col(i) = v.cross(Vector3d::Unit(i));
  return S;
}

VehicleParameters vehicle() {
  VehicleParameters v;
  v.mass_kg = 1.3;
  v.inertia_kgm2 = Vector3d(0.011, 0.013, 0.021);
  v.gravity_mps2 = 9.81;
  return v;
}

struct Gains {
  double kx_h = 9.0, kv_h = 4.0, kx_z = 11.0, kv_z = 5.0;
  Vector3d kR{1.2, 1.4, 0.6}, kW{0.21, 0.25, 0.11};
  ControllerGains<double> table() const {
    ControllerGains<double> g;
    for (auto& c : g.channel) c.setZero();
    g.outer.setZero();
    g.outer(se3_gain::proportional) = kx_h;
    g.outer(se3_gain::derivative) = kv_h;
    g.channel[0](se3_gain::proportional) = kx_z;
    g.channel[0](se3_gain::derivative) = kv_z;
    for (std::size_t i = 1; i < 4; ++i) {
      g.channel[i](se3_gain::proportional) = kR(static_cast<int>(i) - 1);
      g.channel[i](se3_gain::derivative) = kW(static_cast<int>(i) - 1);
    }
    return g;
  }
};

// The moment of Lee et al. eq. 16 given R, Omega, R_d, Omega_d, Omega_dot_d (world-frame z up).
Vector3d moment(const Gains& k, const Vector3d& J, const Matrix3d& R, const Vector3d& W, const Matrix3d& Rd,
                const Vector3d& Wd, const Vector3d& Wd_dot, Vector3d* eR_out = nullptr) {
  const Matrix3d E = Rd.transpose() * R - R.transpose() * Rd;
  const Vector3d eR = 0.5 * Vector3d(E(2, 1), E(0, 2), E(1, 0));
  const Vector3d eW = W - R.transpose() * Rd * Wd;
  const Matrix3d Jm = J.asDiagonal();
  if (eR_out) *eR_out = eR;
  return -k.kR.cwiseProduct(eR) - k.kW.cwiseProduct(eW) + W.cross(Jm * W) -
         Jm * (skew(W) * R.transpose() * Rd * Wd - R.transpose() * Rd * Wd_dot);
}

// Omega = R^T omega_W from the Z-Y-X Euler rates: omega_W = psi_dot e3 + theta_dot Rz e2 + phi_dot Rz Ry e1.
Vector3d body_rates(const Vector3d& eta, const Vector3d& eta_dot) {
  const Matrix3d R = zyx(eta(0), eta(1), eta(2));
  const Matrix3d Rz = zyx(0, 0, eta(2)), RzRy = zyx(0, eta(1), eta(2));
  return R.transpose() * (eta_dot(2) * Vector3d::UnitZ() + eta_dot(1) * Rz.col(1) + eta_dot(0) * RzRy.col(0));
}

// R_d with body z along a, at yaw psi (Z-Y-X): b = Rz(-psi) a = |a| (c_phi s_theta, -s_phi, c_phi c_theta).
Matrix3d desired_rotation(const Vector3d& a, double yaw) {
  const Vector3d b = zyx(0, 0, -yaw) * a;
  return zyx(std::asin(-b(1) / b.norm()), std::atan2(b(0), b(2)), yaw);
}

TEST(Se3Law, OneStepByHandWithATurningYaw) {
  // The vehicle level (at its own yaw) and hovering on the first tick (f_applied = m g), the position
  // errors and the reference acceleration along z only: F_d, its derivatives and the model's
  // acceleration error e_a = (f/m) R e3 - g e3 - p_d_ddot are all vertical, so R_d = Rz(psi_d), and a
  // yaw turning at psi_dot with psi_ddot gives exactly Omega_d = psi_dot e3, Omega_dot_d = psi_ddot e3.
  const VehicleParameters v = vehicle();
  const Gains k;
  Measurement<double> y;
  y.position_W_m = Vector3d(0.1, 0.0, 1.1);
  y.velocity_W_mps = Vector3d(0.5, -0.1, -0.2);
  y.euler_rad = Vector3d(0.0, 0.0, 0.5);
  y.euler_rate_radps = Vector3d(0.3, -0.5, 0.2);
  ReferenceSample<double> r;
  r.value << 0.1, 0.0, 1.0, 0.45;
  r.rate << 0.5, -0.1, 0.0, 0.3;
  r.accel << 0.0, 0.0, 0.2, -0.7;

  const Vector3d ex = y.position_W_m - r.value.head<3>(), ev = y.velocity_W_mps - r.rate.head<3>();
  const Vector3d Kx(k.kx_h, k.kx_h, k.kx_z), Kv(k.kv_h, k.kv_h, k.kv_z);
  const Vector3d Fd = -Kx.cwiseProduct(ex) - Kv.cwiseProduct(ev) + v.mass_kg * v.gravity_mps2 * Vector3d::UnitZ() +
                      v.mass_kg * r.accel.head<3>();
  const Matrix3d R = zyx(y.euler_rad(0), y.euler_rad(1), y.euler_rad(2));
  const Vector3d W = body_rates(y.euler_rad, y.euler_rate_radps);
  const Matrix3d Rd = desired_rotation(Fd, r.value(3));
  ASSERT_NEAR((Rd - zyx(0, 0, r.value(3))).norm(), 0.0, 1e-15);
  const Vector3d Wd = r.rate(3) * Vector3d::UnitZ(), Wd_dot = r.accel(3) * Vector3d::UnitZ();
  Vector3d eR;
  const Vector3d M = moment(k, v.inertia_kgm2, R, W, Rd, Wd, Wd_dot, &eR);
  const double f = Fd.dot(R.col(2));

  Se3Law<double> law(v);
  law.reset();
  const Se3Output<double> out = law.compute(k.table(), y, r);
  EXPECT_NEAR(out.wrench(0), f, 1e-12 * std::abs(f));
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(out.wrench(i + 1), M(i), 1e-12) << "M " << i;
    EXPECT_NEAR(out.e_R(i), eR(i), 1e-12) << "e_R " << i;
  }
  std::printf("f %.6f N, M %.6g %.6g %.6g N m\n", f, M(0), M(1), M(2));
}

// One tick of the law at a general state, with Omega_d, Omega_dot_d from the rotation R_d(t) built by
// hand along a(t) = a + a_dot t + a_ddot t^2 / 2 and psi(t) = psi + psi_dot t + psi_ddot t^2 / 2, by
// central differences (R_d^T R_d_dot = Omega_d^), where
//   a = F_d / m,  a_dot = jerk - (K_x e_v + K_v e_a) / m,  a_ddot = snap - K_x e_a / m,
//   e_a = (f_applied / m) R e3 - g e3 - p_d_ddot.
// Measured: agreement to 3.2e-10 N m at most (the differences' truncation and rounding); the flatness map
// itself is checked to 1e-15 in test_flatness.cc.
void expect_general_tick(double f_applied) {
  const VehicleParameters v = vehicle();
  const double m = v.mass_kg, g = v.gravity_mps2;
  const Gains k;
  Measurement<double> y;
  y.position_W_m = Vector3d(0.05, -0.02, 0.98);
  y.velocity_W_mps = Vector3d(0.1, -0.2, 0.05);
  y.euler_rad = Vector3d(-0.05, 0.1, 0.2);
  y.euler_rate_radps = Vector3d(0.2, 0.1, -0.1);
  ReferenceSample<double> r;
  r.value << 0.0, 0.0, 1.0, 0.25;
  r.rate << 0.0, 0.0, 0.0, 0.3;
  r.accel << 1.1, -0.8, 0.3, -0.2;
  r.jerk << 0.9, 1.3, -0.4, 0.0;
  r.snap << -2.0, 0.7, 0.5, 0.0;
  r.flat = true;
  const Vector3d Kx(k.kx_h, k.kx_h, k.kx_z), Kv(k.kv_h, k.kv_h, k.kv_z);
  const Vector3d ex = y.position_W_m - r.value.head<3>(), ev = y.velocity_W_mps - r.rate.head<3>();
  const Matrix3d R = zyx(y.euler_rad(0), y.euler_rad(1), y.euler_rad(2));
  const Vector3d a0 = r.accel.head<3>() + g * Vector3d::UnitZ() - (Kx.cwiseProduct(ex) + Kv.cwiseProduct(ev)) / m;
  const Vector3d e_a = (f_applied / m) * R.col(2) - g * Vector3d::UnitZ() - r.accel.head<3>();
  const Vector3d a1 = r.jerk.head<3>() - (Kx.cwiseProduct(ev) + Kv.cwiseProduct(e_a)) / m;
  const Vector3d a2 = r.snap.head<3>() - Kx.cwiseProduct(e_a) / m;
  auto Rd_at = [&](double t) {
    return desired_rotation(a0 + a1 * t + 0.5 * a2 * t * t, r.value(3) + r.rate(3) * t + 0.5 * r.accel(3) * t * t);
  };
  auto omega_at = [&](double t) {  // vee(R_d^T R_d_dot) by central differences of R_d
    const double h = 1e-5;
    const Matrix3d S = Rd_at(t).transpose() * (Rd_at(t + h) - Rd_at(t - h)) / (2 * h);
    return Vector3d(S(2, 1), S(0, 2), S(1, 0));
  };
  const double h = 1e-4;
  const Vector3d Wd = omega_at(0.0), Wd_dot = (omega_at(h) - omega_at(-h)) / (2 * h);
  const Vector3d M = moment(k, v.inertia_kgm2, R, body_rates(y.euler_rad, y.euler_rate_radps), Rd_at(0.0), Wd, Wd_dot);
  Se3Law<double> law(v);
  law.reset();
  law.observe_applied(f_applied);
  const Se3Output<double> out = law.compute(k.table(), y, r);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(out.wrench(i + 1), M(i), 2e-9) << "M " << i << " f_applied " << f_applied;
  EXPECT_NEAR(out.wrench(0), m * a0.dot(R.col(2)), 1e-12);
}

TEST(Se3Law, JerkSnapAndTheFeedbackTermsGiveTheRateAndAccelerationOfTheDesiredRotation) {
  expect_general_tick(vehicle().mass_kg * vehicle().gravity_mps2);  // the first tick: f_applied = m g
  expect_general_tick(14.2);  // after a tick that applied 14.2 N
}

TEST(Se3Law, HoversOnTheReferenceWithTheWeightAndNoMoment) {
  const VehicleParameters v = vehicle();
  Measurement<double> y;
  y.position_W_m = Vector3d(1.0, 2.0, 3.0);
  y.euler_rad = Vector3d(0.0, 0.0, 0.7);
  ReferenceSample<double> r;
  r.value << 1.0, 2.0, 3.0, 0.7;
  Se3Law<double> law(v);
  law.reset();
  const Se3Output<double> out = law.compute(Gains().table(), y, r);
  EXPECT_NEAR(out.wrench(0), v.mass_kg * v.gravity_mps2, 1e-12);
  EXPECT_NEAR(out.wrench.tail<3>().norm(), 0.0, 1e-15);
}

TEST(Se3Law, MixerAllocatesTheWrenchWithoutTiltCompensation) {
  // The se3 wrench [f, M] is allocated as it is: A Omega^2 = U (plus layout, eq. 10), whatever the tilt.
  VehicleParameters v = vehicle();
  v.rotors.layout = RotorLayout::plus;
  v.rotors.arm_m = 0.2;
  v.rotors.spin = {RotorSpin::cw, RotorSpin::ccw, RotorSpin::cw, RotorSpin::ccw};
  v.thrust_coefficient = 1e-5;
  v.torque_coefficient = 2e-7;
  v.rotor_speed_min_radps = 10.0;
  v.rotor_speed_max_radps = 2000.0;
  const Mixer mixer(v, 0.5);
  const Eigen::Vector4d U(13.0, 0.05, -0.03, 0.002);
  const MixerOutput<double> out = mixer.allocate<double>(U);
  // U1 = b sum s_i, U2 = d b (s4 - s2), U3 = d b (s3 - s1), U4 = k (s1 - s2 + s3 - s4), s_i = Omega_i^2.
  Eigen::Vector4d s;
  for (int i = 0; i < 4; ++i) s(i) = out.rotor_speed_cmd_radps(i) * out.rotor_speed_cmd_radps(i);
  const double b = 1e-5, d = 0.2, kq = 2e-7;
  EXPECT_NEAR(b * s.sum(), U(0), 1e-12 * U(0));
  EXPECT_NEAR(d * b * (s(3) - s(1)), U(1), 1e-14);
  EXPECT_NEAR(d * b * (s(2) - s(0)), U(2), 1e-14);
  EXPECT_NEAR(kq * (s(0) - s(1) + s(2) - s(3)), U(3), 1e-14);
  EXPECT_EQ(out.saturated_rotors, 0);
  EXPECT_NEAR((out.virtual_input_applied - U).norm(), 0.0, 1e-12);
}

}  // namespace
}  // namespace quadtune
