// Reference trajectories: every signal and path has analytic rates and accelerations (and, for the
// flat kinds, jerks and snaps) that agree with central finite differences; known values at known
// instants. Their JSON form is tested in tests/io/test_reference_json.cc.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "quadtune/sim/reference.hpp"

namespace quadtune {
namespace {

// rate ~ (value(t+h) - value(t-h)) / 2h and accel ~ (rate(t+h) - rate(t-h)) / 2h, relative to the scale
// of the quantity being differentiated (errors O(h^2) times the third derivative).
void expect_derivatives_match(const Reference& ref, const std::vector<double>& times, double tolerance = 1e-6) {
  const double h = 1e-5;
  for (double t : times) {
    const auto lo = ref.at(t - h), mid = ref.at(t), hi = ref.at(t + h);
    for (int i = 0; i < 4; ++i) {
      const double fd_rate = (hi.value(i) - lo.value(i)) / (2 * h);
      const double fd_accel = (hi.rate(i) - lo.rate(i)) / (2 * h);
      EXPECT_NEAR(mid.rate(i), fd_rate, tolerance * (1.0 + std::abs(fd_rate))) << "channel " << i << " t " << t;
      EXPECT_NEAR(mid.accel(i), fd_accel, tolerance * (1.0 + std::abs(fd_accel))) << "channel " << i << " t " << t;
      if (!mid.flat) {
        EXPECT_EQ(mid.jerk(i), 0.0);
        EXPECT_EQ(mid.snap(i), 0.0);
        continue;
      }
      // Flat kinds: jerk ~ (accel(t+h) - accel(t-h)) / 2h, snap ~ (jerk(t+h) - jerk(t-h)) / 2h.
      const double fd_jerk = (hi.accel(i) - lo.accel(i)) / (2 * h);
      const double fd_snap = (hi.jerk(i) - lo.jerk(i)) / (2 * h);
      EXPECT_NEAR(mid.jerk(i), fd_jerk, tolerance * (1.0 + std::abs(fd_jerk))) << "channel " << i << " t " << t;
      EXPECT_NEAR(mid.snap(i), fd_snap, tolerance * (1.0 + std::abs(fd_snap))) << "channel " << i << " t " << t;
    }
  }
}

void expect_near(const Eigen::Vector3d& actual, const Eigen::Vector3d& expected, double tolerance = 1e-14) {
  EXPECT_LT((actual - expected).norm(), tolerance) << actual.transpose() << " vs " << expected.transpose();
}

Signal hold(double v) { return HoldSignal{v}; }
Signal step(double from, double to, double start, double rise) { return StepSignal{from, to, start, rise}; }
Signal sines() {  // a persistently exciting sum of three sines
  return SinesSignal{0.5, {{1.0, 1.0, 0.0}, {0.3, 2.7, 0.4}, {0.1, 6.1, -1.2}}};
}
// z, roll, pitch, yaw (attitude mode)
ChannelReference attitude_channels() {
  return ChannelReference({step(0.0, 2.0, 1.0, 2.0), sines(), hold(0.1), step(0.5, -0.5, 0.0, 0.5)});
}
WaypointPath waypoints() {
  return WaypointPath{{{0.0, {0.0, 0.0, 1.0}}, {2.0, {1.0, -2.0, 1.5}}, {3.0, {1.0, -2.0, 3.0}}}};
}
PathReference with_path(Path path) { return PathReference(std::move(path), sines()); }

TEST(SmoothStep, QuinticWithFlatEnds) {
  EXPECT_EQ(smoothstep(0.0).value, 0.0);
  EXPECT_EQ(smoothstep(1.0).value, 1.0);
  EXPECT_DOUBLE_EQ(smoothstep(0.5).value, 0.5);
  EXPECT_DOUBLE_EQ(smoothstep(0.5).rate, 1.875);  // the peak slope 30/16
  EXPECT_DOUBLE_EQ(smoothstep(0.5).accel, 0.0);
  EXPECT_EQ(smoothstep(-1.0).value, 0.0);
  EXPECT_EQ(smoothstep(2.0).value, 1.0);
  EXPECT_EQ(smoothstep(1e-9).accel > 0.0, true);
}

TEST(Reference, SignalsHaveAnalyticDerivatives) {
  const ChannelReference ref = attitude_channels();
  // Before, inside (both steps' transitions) and after the transitions, and across the sines.
  expect_derivatives_match(ref, {0.1, 0.25, 0.4, 1.3, 2.0, 2.7, 3.5, 7.9});
}

TEST(Reference, StepHasKnownValues) {
  const ChannelReference ref = attitude_channels();
  EXPECT_EQ(ref.at(0.0).value(0), 0.0);  // z: 0 -> 2 over [1, 3]
  EXPECT_EQ(ref.at(1.0).value(0), 0.0);
  EXPECT_EQ(ref.at(1.0).rate(0), 0.0);
  EXPECT_DOUBLE_EQ(ref.at(2.0).value(0), 1.0);
  EXPECT_DOUBLE_EQ(ref.at(2.0).rate(0), 2.0 * 1.875 / 2.0);
  EXPECT_EQ(ref.at(3.0).value(0), 2.0);
  EXPECT_EQ(ref.at(3.0).accel(0), 0.0);
  EXPECT_EQ(ref.at(100.0).value(0), 2.0);
  EXPECT_EQ(ref.at(5.0).value(2), 0.1);  // pitch hold
  EXPECT_EQ(ref.at(5.0).rate(2), 0.0);
  EXPECT_EQ(ref.at(0.0).value(3), 0.5);  // yaw step starting at 0
  EXPECT_EQ(ref.at(0.5).value(3), -0.5);
}

TEST(Reference, SinesMatchStdSin) {
  const ChannelReference ref = attitude_channels();
  for (double t : {0.0, 0.7, 3.1, 12.0}) {
    const double expected = 0.5 + std::sin(t) + 0.3 * std::sin(2.7 * t + 0.4) + 0.1 * std::sin(6.1 * t - 1.2);
    EXPECT_NEAR(ref.at(t).value(1), expected, 1e-15);
  }
  // The paper's sin t.
  SinesSignal paper{0.0, {{1.0, 1.0, 0.0}}};
  for (double t : {0.0, 1.0, 2.5}) {
    EXPECT_EQ(paper.at(t).value, std::sin(t));
    EXPECT_EQ(paper.at(t).rate, std::cos(t));
    EXPECT_EQ(paper.at(t).accel, -std::sin(t));
  }
}

TEST(Reference, CircleAndFigureEight) {
  const PathReference c = with_path(CirclePath{{1.0, 2.0, 3.0}, 2.0, 0.8, 0.0});
  expect_near(c.at(0.0).value.head<3>(), {3.0, 2.0, 3.0});
  expect_near(c.at(0.0).rate.head<3>(), {0.0, 1.6, 0.0});    // r w
  expect_near(c.at(0.0).accel.head<3>(), {-1.28, 0.0, 0.0});  // centripetal r w^2
  for (double t : {0.3, 4.0, 9.0}) EXPECT_NEAR((c.at(t).value.head<2>() - Eigen::Vector2d(1, 2)).norm(), 2.0, 1e-14);
  expect_derivatives_match(c, {0.0, 0.9, 3.3, 10.0});

  const PathReference e = with_path(FigureEightPath{{0.0, 0.0, 1.5}, 3.0, 0.5});
  EXPECT_EQ(e.at(0.0).value.head<3>(), Eigen::Vector3d(0.0, 0.0, 1.5));
  EXPECT_NEAR(e.at(std::numbers::pi).value(0), 3.0, 1e-14);  // w t = pi/2: the far end of the eight
  EXPECT_NEAR(e.at(std::numbers::pi).value(1), 0.0, 1e-14);
  expect_derivatives_match(e, {0.0, 1.1, 2.9, 7.4});
}

TEST(Reference, CircleAndFigureEightJerkAndSnapInClosedForm) {
  // Circle: jerk = r w^3 (sin, -cos, 0) (|jerk| = r w^3, perpendicular to the acceleration),
  // snap = -w^2 accel. Figure-eight: each coordinate is a sine, so snap = w_k^4 (p - c) per coordinate.
  const PathReference c = with_path(CirclePath{{1.0, 2.0, 3.0}, 2.0, 0.8, 0.3});
  for (double t : {0.0, 1.7, 6.2}) {
    const ReferenceSample<double> s = c.at(t);
    EXPECT_TRUE(s.flat);
    EXPECT_NEAR(s.jerk.head<3>().norm(), 2.0 * 0.8 * 0.8 * 0.8, 1e-14);
    EXPECT_NEAR(s.jerk.head<3>().dot(s.accel.head<3>()), 0.0, 1e-14);
    expect_near(s.snap.head<3>(), -0.64 * s.accel.head<3>(), 1e-14);
    // Counter-clockwise: the jerk is the acceleration turned by +90 deg times w.
    expect_near(s.jerk.head<3>(), 0.8 * Eigen::Vector3d(-s.accel(1), s.accel(0), 0.0), 1e-14);
  }
  const PathReference e = with_path(FigureEightPath{{0.0, 0.0, 1.5}, 3.0, 0.5});
  for (double t : {0.4, 2.2, 9.1}) {
    const ReferenceSample<double> s = e.at(t);
    EXPECT_NEAR(s.snap(0), std::pow(0.5, 4) * s.value(0), 1e-14);
    EXPECT_NEAR(s.snap(1), std::pow(1.0, 4) * s.value(1), 1e-14);
    EXPECT_NEAR(s.jerk(0), -0.25 * s.rate(0), 1e-14);  // x = a sin(w t): x''' = -w^2 x'
    EXPECT_NEAR(s.jerk(1), -1.0 * s.rate(1), 1e-14);
  }
}

TEST(Reference, OnlyKindsSmoothToSnapAreFlat) {
  // Flat: circle, figure-eight, holds and sines. Not flat (the command filter supplies the attitude
  // references' derivatives, docs/controller.md §7.1): steps, waypoints, CSV splines.
  const CirclePath unit_circle{{0.0, 0.0, 1.0}, 1.0, 1.0, 0.0};
  EXPECT_TRUE(with_path(unit_circle).at(1.0).flat);
  EXPECT_FALSE(with_path(waypoints()).at(1.0).flat);
  EXPECT_FALSE(PathReference(unit_circle, step(0.0, 1.0, 0.0, 1.0)).at(1.0).flat);
  EXPECT_FALSE(attitude_channels().at(1.0).flat);  // has steps
  const ChannelReference r({sines(), hold(2.0), sines(), hold(0.3)});  // x, y, z, yaw (position mode)
  EXPECT_TRUE(r.at(1.0).flat);
  expect_derivatives_match(r, {0.0, 0.8, 2.6, 5.5});
  // A sum of sines: snap = sum A w^4 sin(.), jerk = -sum A w^3 cos(.).
  const double t = 0.8;
  const double snap = std::sin(t) + 0.3 * std::pow(2.7, 4) * std::sin(2.7 * t + 0.4) +
                      0.1 * std::pow(6.1, 4) * std::sin(6.1 * t - 1.2);
  const double jerk = -std::cos(t) - 0.3 * std::pow(2.7, 3) * std::cos(2.7 * t + 0.4) -
                      0.1 * std::pow(6.1, 3) * std::cos(6.1 * t - 1.2);
  EXPECT_NEAR(r.at(t).snap(0), snap, 1e-13);
  EXPECT_NEAR(r.at(t).jerk(0), jerk, 1e-13);
}

TEST(Reference, WaypointsRestAtEveryPoint) {
  const PathReference ref = with_path(waypoints());
  const Eigen::Vector3d points[] = {{0.0, 0.0, 1.0}, {1.0, -2.0, 1.5}, {1.0, -2.0, 3.0}};
  const double times[] = {0.0, 2.0, 3.0};
  for (int k = 0; k < 3; ++k) {
    const auto s = ref.at(times[k]);
    EXPECT_EQ(s.value.head<3>(), points[k]) << k;
    EXPECT_EQ(s.rate.head<3>(), Eigen::Vector3d::Zero()) << k;
    EXPECT_EQ(s.accel.head<3>(), Eigen::Vector3d::Zero()) << k;
  }
  expect_near(ref.at(1.0).value.head<3>(), (points[0] + points[1]) / 2);  // mid-segment: s(1/2) = 1/2
  EXPECT_EQ(ref.at(50.0).value.head<3>(), points[2]);
  expect_derivatives_match(ref, {0.3, 1.0, 1.7, 2.2, 2.5, 2.9, 4.0});
}

// A natural cubic spline through four samples: through each, zero acceleration at both ends,
// held after the last; samples of a straight line at constant speed give exactly that line.
TEST(SplinePath, IsANaturalCubicThroughItsSamples) {
  const PathReference ref(SplinePath({0.0, 1.0, 2.5, 3.0}, {{0, 0, 1}, {1, 0.5, 1.2}, {1.5, 2, 1.0}, {0, 2.5, 0.5}}),
                          sines());
  expect_near(ref.at(0.0).value.head<3>(), {0, 0, 1});
  expect_near(ref.at(1.0).value.head<3>(), {1, 0.5, 1.2});
  expect_near(ref.at(2.5).value.head<3>(), {1.5, 2, 1.0});
  EXPECT_NEAR(ref.at(1e-12).accel.head<3>().norm(), 0.0, 1e-9);  // natural end conditions
  EXPECT_NEAR(ref.at(3.0 - 1e-12).accel.head<3>().norm(), 0.0, 1e-9);
  EXPECT_EQ(ref.at(10.0).value.head<3>(), Eigen::Vector3d(0, 2.5, 0.5));
  expect_derivatives_match(ref, {0.2, 0.9, 1.0, 1.6, 2.5, 2.8}, 1e-5);

  const SplinePath line({0.0, 0.5, 2.0, 3.0}, {{0, 0, 0}, {1, 0, 0}, {4, 0, 0}, {6, 0, 0}});
  for (double t : {0.2, 1.3, 2.7}) {
    EXPECT_NEAR(line.at(t).p_W_m.x(), 2.0 * t, 1e-13);
    EXPECT_NEAR(line.at(t).v_W_mps.x(), 2.0, 1e-13);
    EXPECT_NEAR(line.at(t).a_W_mps2.x(), 0.0, 1e-13);
  }
}

}  // namespace
}  // namespace quadtune
