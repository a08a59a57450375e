// The flatness map (runtime/flatness.hpp, docs/controller.md §7.2) against mathematics:
//   - a circle flown at constant yaw has a closed-form tilt, body-rate magnitude and, at t = 0,
//     closed-form Euler angles, rates, angular accelerations and body rates;
//   - along a general smooth trajectory with a turning yaw, every derivative the map returns
//     agrees with central finite differences of the quantity below it (angles -> rates -> angular
//     accelerations; R -> body rates by Omega^ = R^T R_dot; body rates -> body accelerations);
//   - the outer loop's flat step is the map of the reference plus the command filter of the
//     feedback's correction, computed by hand.
// The expected values are written with std:: arithmetic, not with the code under test.
#include <gtest/gtest.h>

#include <cmath>

#include "quadtune/runtime/flatness.hpp"
#include "quadtune/runtime/outer_loop.hpp"

namespace quadtune {
namespace {

constexpr double kG = 9.81;

// The specific thrust of a circle p = r (cos w t, sin w t, h) and its first two derivatives.
struct Thrust {
  Eigen::Vector3d a, a_dot, a_ddot;
};
Thrust circle(double r, double w, double t) {
  const double c = std::cos(w * t), s = std::sin(w * t);
  return {{-r * w * w * c, -r * w * w * s, kG}, {r * w * w * w * s, -r * w * w * w * c, 0.0},
          {r * w * w * w * w * c, r * w * w * w * w * s, 0.0}};
}

TEST(Flatness, CircleAtConstantYawInClosedForm) {
  const double r = 0.5, w = 1.3;
  const double horizontal = r * w * w, norm = std::sqrt(horizontal * horizontal + kG * kG);
  const double tilt = std::atan(horizontal / kG);  // tan(tilt) = r w^2 / g
  for (double t : {0.0, 0.4, 1.9, 3.3}) {
    const Thrust th = circle(r, w, t);
    const FlatAttitude<double> f = flat_attitude<double>(th.a, th.a_dot, th.a_ddot, 0.0, 0.0, 0.0);
    // The body z axis is a / |a|, tilted by the constant angle.
    EXPECT_NEAR(std::acos(std::cos(f.euler(0)) * std::cos(f.euler(1))), tilt, 1e-12) << t;
    EXPECT_NEAR((f.R.col(2) - th.a / norm).norm(), 0.0, 1e-12) << t;
    // z_b cones about the vertical at w: |z_b_dot| = w sin(tilt) is the body rate across z_b.
    EXPECT_NEAR(std::hypot(f.body_rate(0), f.body_rate(1)), w * std::sin(tilt), 1e-12) << t;
  }
  // t = 0: a = (-r w^2, 0, g), a_dot = (0, -r w^3, 0), a_ddot = (r w^4, 0, 0), psi = 0.
  //   theta = atan2(a1, a3) = -atan(r w^2 / g), phi = 0
  //   theta_dot = (a3 a1' - a1 a3') / (a1^2 + a3^2) = 0, phi_dot = -a2' / |a| = r w^3 / |a|
  //   theta_ddot = a3 a1'' / (a1^2 + a3^2) = g r w^4 / |a|^2, phi_ddot = 0 (|a| is constant, a2 = a2'' = 0)
  //   Omega = (phi_dot, theta_dot, 0), Omega_dot = (0, theta_ddot, 0) (phi = theta_dot = psi_dot = 0)
  const Thrust th = circle(r, w, 0.0);
  const FlatAttitude<double> f = flat_attitude<double>(th.a, th.a_dot, th.a_ddot, 0.0, 0.0, 0.0);
  const double phi_dot = r * w * w * w / norm, theta_ddot = kG * r * w * w * w * w / (norm * norm);
  const Eigen::Vector3d euler(0.0, -std::atan(horizontal / kG), 0.0), euler_rate(phi_dot, 0.0, 0.0),
      euler_accel(0.0, theta_ddot, 0.0);
  EXPECT_NEAR((f.euler - euler).norm(), 0.0, 1e-15);
  EXPECT_NEAR((f.euler_rate - euler_rate).norm(), 0.0, 1e-15);
  EXPECT_NEAR((f.euler_accel - euler_accel).norm(), 0.0, 1e-15);
  EXPECT_NEAR((f.body_rate - Eigen::Vector3d(phi_dot, 0.0, 0.0)).norm(), 0.0, 1e-15);
  EXPECT_NEAR((f.body_accel - Eigen::Vector3d(0.0, theta_ddot, 0.0)).norm(), 0.0, 1e-15);
}

// A general trajectory: a figure-eight with a vertical sine and a turning yaw.
struct General {
  Eigen::Vector3d a, a_dot, a_ddot;
  double yaw, yaw_rate, yaw_accel;
};
General general(double t) {
  const double A = 1.5, w = 0.9, B = 0.4, v = 1.7;
  General g;
  g.a = {-A * w * w * std::sin(w * t), -2.0 * A * w * w * std::sin(2 * w * t), kG - B * v * v * std::sin(v * t)};
  g.a_dot = {-A * w * w * w * std::cos(w * t), -4.0 * A * w * w * w * std::cos(2 * w * t),
             -B * v * v * v * std::cos(v * t)};
  g.a_ddot = {A * std::pow(w, 4) * std::sin(w * t), 8.0 * A * std::pow(w, 4) * std::sin(2 * w * t),
              B * std::pow(v, 4) * std::sin(v * t)};
  g.yaw = 0.3 + 0.8 * std::sin(0.7 * t);
  g.yaw_rate = 0.56 * std::cos(0.7 * t);
  g.yaw_accel = -0.392 * std::sin(0.7 * t);
  return g;
}
FlatAttitude<double> map_at(double t) {
  const General g = general(t);
  return flat_attitude<double>(g.a, g.a_dot, g.a_ddot, g.yaw, g.yaw_rate, g.yaw_accel);
}

TEST(Flatness, DerivativesAgreeWithFiniteDifferences) {
  const double h = 1e-5;
  for (double t : {0.0, 0.7, 2.3, 4.1, 6.6}) {
    const FlatAttitude<double> lo = map_at(t - h), mid = map_at(t), hi = map_at(t + h);
    const General g = general(t);
    // The attitude: R e3 = a / |a|, R is the Z-Y-X rotation of the angles, yaw is psi_d.
    EXPECT_NEAR((mid.R.col(2) - g.a.normalized()).norm(), 0.0, 1e-14) << t;
    EXPECT_NEAR((mid.R.transpose() * mid.R - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-14) << t;
    EXPECT_NEAR(mid.euler(2), g.yaw, 1e-15) << t;
    // Measured: central differences agree to 1.3e-10 at most here (O(h^2) plus rounding over 2h).
    const Eigen::Vector3d fd_rate = (hi.euler - lo.euler) / (2 * h);
    const Eigen::Vector3d fd_accel = (hi.euler_rate - lo.euler_rate) / (2 * h);
    EXPECT_NEAR((mid.euler_rate - fd_rate).norm(), 0.0, 1e-9) << t;
    EXPECT_NEAR((mid.euler_accel - fd_accel).norm(), 0.0, 1e-9) << t;
    // Body rates from the rotation itself: Omega^ = R^T R_dot.
    const Eigen::Matrix3d W = mid.R.transpose() * (hi.R - lo.R) / (2 * h);
    const Eigen::Vector3d omega_fd(0.5 * (W(2, 1) - W(1, 2)), 0.5 * (W(0, 2) - W(2, 0)), 0.5 * (W(1, 0) - W(0, 1)));
    EXPECT_NEAR((mid.body_rate - omega_fd).norm(), 0.0, 1e-9) << t;
    EXPECT_NEAR((mid.body_accel - (hi.body_rate - lo.body_rate) / (2 * h)).norm(), 0.0, 1e-9) << t;
  }
}

TEST(Flatness, OuterLoopFlatStepIsTheReferenceAttitudePlusTheFilteredCorrection) {
  // docs/controller.md §7.2: out = (the flatness map of the reference alone) + (the command filter of
  // the correction delta = cmd - reference attitude), over three ticks, with the drag feedforward d.
  const double kp = 2.0, kd = 1.5, tilt_max = 0.6, w = 8.0, z = 0.7, d = 0.3, dt = 0.01;
  OuterLoopGains<double> k;
  k << kp, kd, tilt_max, w, z, d;
  const Eigen::Vector3d vel_d(1.2, -0.7, 0.15);  // the reference velocity
  CommandFilteredOuterLoop<double> loop(dt, kG);
  struct In {
    double ex, ey, vx, vy;
    Eigen::Vector3d accel, jerk, snap;
    double yaw, yaw_rate, yaw_accel;
  };
  const In inputs[] = {{0.3, -0.2, 0.1, 0.4, {0.5, -0.3, 0.2}, {0.7, 0.2, -0.1}, {-0.4, 0.3, 0.5}, 0.4, -0.3, 0.2},
                       {0.2, -0.1, 0.0, 0.3, {0.45, -0.25, 0.1}, {0.6, 0.3, -0.2}, {-0.3, 0.2, 0.4}, 0.39, -0.28, 0.1},
                       {-0.1, 0.2, -0.3, 0.1, {0.4, -0.2, 0.0}, {0.5, 0.4, -0.1}, {-0.2, 0.1, 0.3}, 0.38, -0.25, 0.0}};
  double d_angle[2] = {0, 0}, d_rate[2] = {0, 0};
  bool first = true;
  for (const In& in : inputs) {
    // The reference alone: a_ref = accel + d vel + g e3, derivatives jerk + d accel and snap + d jerk.
    const Eigen::Vector3d a_ref = in.accel + d * vel_d + kG * Eigen::Vector3d::UnitZ();
    const FlatAttitude<double> ref = flat_attitude<double>(a_ref, in.jerk + d * in.accel, in.snap + d * in.jerk, in.yaw,
                                                           in.yaw_rate, in.yaw_accel);
    // The command with feedback, by the formulas of §7.
    const Eigen::Vector3d a(in.accel(0) + d * vel_d(0) - kp * in.ex - kd * in.vx,
                            in.accel(1) + d * vel_d(1) - kp * in.ey - kd * in.vy, in.accel(2) + d * vel_d(2) + kG);
    const double c = std::cos(in.yaw), s = std::sin(in.yaw);
    const double cmd[2] = {std::asin((a(0) * s - a(1) * c) / a.norm()), std::atan2(a(0) * c + a(1) * s, a(2))};
    double d_accel[2] = {0, 0};
    for (int i = 0; i < 2; ++i) {
      const double delta = cmd[i] - ref.euler(i);
      if (first) {
        d_angle[i] = delta;
        d_rate[i] = 0.0;
      } else {
        d_accel[i] = w * w * (delta - d_angle[i]) - 2.0 * z * w * d_rate[i];
        d_rate[i] += dt * d_accel[i];
        d_angle[i] += dt * d_rate[i];
      }
    }
    first = false;
    const AttitudeCommand<double> out = loop.step_flat(k, Eigen::Vector2d(in.ex, in.ey), Eigen::Vector2d(in.vx, in.vy),
                                                       vel_d, in.accel, in.jerk, in.snap, in.yaw, in.yaw_rate, in.yaw_accel);
    for (int i = 0; i < 2; ++i) {
      EXPECT_NEAR(out.angle(i), ref.euler(i) + d_angle[i], 1e-14) << i;
      EXPECT_NEAR(out.rate(i), ref.euler_rate(i) + d_rate[i], 1e-12) << i;
      EXPECT_NEAR(out.accel(i), ref.euler_accel(i) + d_accel[i], 1e-11) << i;
    }
  }
  // With no error the correction is zero: the reference attitude and its derivatives pass unfiltered.
  CommandFilteredOuterLoop<double> exact(dt, kG);
  const In& in = inputs[0];
  const FlatAttitude<double> ref =
      flat_attitude<double>(in.accel + d * vel_d + kG * Eigen::Vector3d::UnitZ(), in.jerk + d * in.accel,
                            in.snap + d * in.jerk, in.yaw, in.yaw_rate, in.yaw_accel);
  for (int tick = 0; tick < 3; ++tick) {
    const AttitudeCommand<double> out = exact.step_flat(k, Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero(), vel_d,
                                                        in.accel, in.jerk, in.snap, in.yaw, in.yaw_rate, in.yaw_accel);
    for (int i = 0; i < 2; ++i) {
      EXPECT_NEAR(out.angle(i), ref.euler(i), 1e-15);
      EXPECT_NEAR(out.rate(i), ref.euler_rate(i), 1e-13);
      EXPECT_NEAR(out.accel(i), ref.euler_accel(i), 1e-11);
    }
  }

  // Beyond tilt_max: the angle is held on the limit, with no rate or acceleration.
  CommandFilteredOuterLoop<double> far_loop(dt, kG);
  const AttitudeCommand<double> far = far_loop.step_flat(k, Eigen::Vector2d(-9.0, 0.0), Eigen::Vector2d::Zero(),
                                                         vel_d, in.accel, in.jerk, in.snap, 0.0, 0.0, 0.0);
  EXPECT_EQ(far.angle(1), tilt_max);
  EXPECT_EQ(far.rate(1), 0.0);
  EXPECT_EQ(far.accel(1), 0.0);
  EXPECT_NE(far.rate(0), 0.0);  // roll stays inside its limit and keeps its feedforward
}

}  // namespace
}  // namespace quadtune
