// The references smooth to snap built from data (docs/controller.md §7.3): minimum-snap waypoint
// segments and the quintic CSV spline. Minimum snap: the waypoints are hit, the path is at rest at
// both ends, position .. snap are continuous at interior waypoints (and, as the minimiser must be,
// up to the 6th derivative), the snap integral is no larger than the rest-to-rest quintic path's
// (computed here by hand), two waypoints give the known septic, derivatives agree with finite
// differences. Quintic spline: interpolates, C4, natural ends, and converges on an analytic signal
// at the orders h^6 .. h^2 for value .. snap.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>

#include "quadtune/core/strict_json.hpp"
#include "quadtune/io/csv.hpp"
#include "quadtune/io/reference_json.hpp"

namespace quadtune {
namespace {

using nlohmann::json;

std::vector<Waypoint> uneven_waypoints() {
  return {{0.0, {0.0, 0.0, 1.0}}, {1.5, {1.0, -0.5, 1.2}}, {2.2, {1.8, 0.4, 1.0}},
          {4.0, {0.5, 1.5, 2.0}}, {4.8, {-0.3, 1.0, 1.5}}, {7.0, {0.0, 0.0, 1.0}}};
}

// PathSample's derivative of the given order (0 .. 4).
Eigen::Vector3d order_of(const PathSample& p, int k) {
  switch (k) {
    case 0: return p.p_W_m;
    case 1: return p.v_W_mps;
    case 2: return p.a_W_mps2;
    case 3: return p.j_W_mps3;
    default: return p.s_W_mps4;
  }
}

TEST(MinimumSnap, HitsEveryWaypointAndRestsAtTheEnds) {
  const auto points = uneven_waypoints();
  const MinimumSnapPath path(points);
  for (const Waypoint& w : points) {
    EXPECT_LT((path.derivative(w.time_s, 0) - w.p_W_m).norm(), 1e-12) << "t " << w.time_s;
    EXPECT_LT((path.derivative(w.time_s, 0, true) - w.p_W_m).norm(), 1e-12) << "t " << w.time_s;
  }
  for (int k = 1; k <= 3; ++k) {
    EXPECT_LT(path.derivative(0.0, k).norm(), 1e-10) << "order " << k;
    EXPECT_LT(path.derivative(7.0, k).norm(), 1e-10) << "order " << k;
  }
  EXPECT_EQ(path.at(-1.0).p_W_m, points.front().p_W_m);  // held outside
  EXPECT_EQ(path.at(9.0).p_W_m, points.back().p_W_m);
  EXPECT_EQ(path.at(9.0).s_W_mps4, Eigen::Vector3d::Zero());
}

TEST(MinimumSnap, ContinuousToSnapAndStationaryAtInteriorWaypoints) {
  const auto points = uneven_waypoints();
  const MinimumSnapPath path(points);
  for (std::size_t i = 1; i + 1 < points.size(); ++i) {
    const double t = points[i].time_s;
    for (int k = 0; k <= 4; ++k) {  // imposed: position .. snap
      const Eigen::Vector3d left = path.derivative(t, k, true), right = path.derivative(t, k);
      EXPECT_LT((left - right).norm(), 1e-9 * (1.0 + right.norm())) << "waypoint " << i << " order " << k;
    }
    for (int k = 5; k <= 6; ++k) {  // not imposed: the minimiser's Euler-Lagrange condition (C6)
      const Eigen::Vector3d left = path.derivative(t, k, true), right = path.derivative(t, k);
      EXPECT_LT((left - right).norm(), 1e-7 * (1.0 + right.norm())) << "waypoint " << i << " order " << k;
    }
    // the 7th derivative is free to jump (it does, or the path would be one polynomial)
  }
}

TEST(MinimumSnap, TwoWaypointsGiveTheRestToRestSeptic) {
  // p = p0 + D (35 tau^4 - 84 tau^5 + 70 tau^6 - 20 tau^7): at rest to jerk at both ends, unique.
  const Eigen::Vector3d p0(1.0, 2.0, 3.0), D(-0.5, 1.5, 0.25);
  const double T = 2.5;
  const MinimumSnapPath path({{0.0, p0}, {T, p0 + D}});
  for (double tau : {0.1, 0.37, 0.5, 0.81}) {
    const double s = tau * tau * tau * tau * (35.0 - 84.0 * tau + 70.0 * tau * tau - 20.0 * tau * tau * tau);
    const double s4 = 840.0 - 10080.0 * tau + 25200.0 * tau * tau - 16800.0 * tau * tau * tau;  // d^4 s / dtau^4
    const PathSample p = path.at(tau * T);
    EXPECT_LT((p.p_W_m - (p0 + s * D)).norm(), 1e-12) << tau;
    EXPECT_LT((p.s_W_mps4 - s4 / (T * T * T * T) * D).norm(), 1e-9) << tau;
  }
  // J = |D|^2 / T^7 times the integral of (d^4 s/dtau^4)^2 on [0, 1]; by hand,
  // s'''' = 840 (1 - 12 tau + 30 tau^2 - 20 tau^3), whose square integrates to 840^2 / 7 = 100800.
  EXPECT_NEAR(path.snap_cost(), 100800.0 * D.squaredNorm() / std::pow(T, 7), 1e-9 * path.snap_cost());
}

TEST(MinimumSnap, SnapIntegralBelowTheRestToRestQuintics) {
  // Rest-to-rest quintic segment p_k + D s(tau): s'''' = 720 tau - 360, whose square integrates to
  // 360^2 / 3 = 43200 on [0, 1]; so J_quintic = sum_k 43200 |D_k|^2 / T_k^7.
  const auto points = uneven_waypoints();
  double J_quintic = 0.0;
  for (std::size_t k = 0; k + 1 < points.size(); ++k)
    J_quintic += 43200.0 * (points[k + 1].p_W_m - points[k].p_W_m).squaredNorm() /
                 std::pow(points[k + 1].time_s - points[k].time_s, 7);
  // The same integral of the rest-to-rest WaypointPath by quadrature, to tie the formula to the code.
  const WaypointPath quintic{points};
  double J_quadrature = 0.0;
  for (std::size_t k = 0; k + 1 < points.size(); ++k) {
    const double T = points[k + 1].time_s - points[k].time_s;
    const Eigen::Vector3d D = points[k + 1].p_W_m - points[k].p_W_m;
    for (int j = 0; j < 1000; ++j) {  // midpoint rule in tau on the analytic snap
      const double tau = (j + 0.5) / 1000.0;
      J_quadrature += ((720.0 * tau - 360.0) / std::pow(T, 4) * D).squaredNorm() * T / 1000.0;
    }
    // and the path's acceleration agrees with s'' D / T^2 (the quintic really is the shipped one)
    const double tau = 0.3, s2 = 60.0 * tau * (1 - tau) * (1 - 2 * tau);
    EXPECT_LT((quintic.at(points[k].time_s + tau * T).a_W_mps2 - s2 / (T * T) * D).norm(), 1e-9);
  }
  EXPECT_NEAR(J_quadrature, J_quintic, 1e-5 * J_quintic);
  const MinimumSnapPath path(points);
  EXPECT_LT(path.snap_cost(), J_quintic);
  // and by quadrature of the path's own snap, the cost it reports
  double J_path = 0.0;
  const int n = 70000;
  for (int j = 0; j < n; ++j) {
    const double t = 7.0 * (j + 0.5) / n;
    J_path += path.at(t).s_W_mps4.squaredNorm() * 7.0 / n;
  }
  EXPECT_NEAR(J_path, path.snap_cost(), 1e-4 * path.snap_cost());
}

TEST(MinimumSnap, DerivativesAgreeWithFiniteDifferences) {
  const MinimumSnapPath path(uneven_waypoints());
  const double h = 1e-4;
  for (double t : {0.3, 1.2, 1.9, 3.1, 4.4, 6.5}) {
    const PathSample lo = path.at(t - h), mid = path.at(t), hi = path.at(t + h);
    for (int k = 1; k <= 4; ++k) {
      // central differences of the order below: error O(h^2) times the order above
      const Eigen::Vector3d fd = (order_of(hi, k - 1) - order_of(lo, k - 1)) / (2 * h);
      EXPECT_LT((order_of(mid, k) - fd).norm(), 1e-5 * (1.0 + fd.norm())) << "t " << t << " order " << k;
    }
    // and of the position directly: the fourth central difference approximates the snap
    const double H = 2e-3;
    const Eigen::Vector3d d4 = (path.at(t + 2 * H).p_W_m - 4.0 * path.at(t + H).p_W_m + 6.0 * mid.p_W_m -
                                4.0 * path.at(t - H).p_W_m + path.at(t - 2 * H).p_W_m) /
                               (H * H * H * H);
    EXPECT_LT((mid.s_W_mps4 - d4).norm(), 1e-3 * (1.0 + d4.norm())) << "t " << t;
  }
}

TEST(MinimumSnap, ReadFromJsonAsAFlatReference) {
  json points = json::array();
  for (const Waypoint& w : uneven_waypoints())
    points.push_back({{"time_s", w.time_s}, {"position_m", {w.p_W_m.x(), w.p_W_m.y(), w.p_W_m.z()}}});
  const json j = {{"path", {{"type", "waypoints"}, {"points", points}, {"segments", "minimum_snap"}}},
                  {"yaw", {{"type", "hold"}, {"value", 0.2}}}};
  JsonReader r(j, "problem.json", "/reference");
  const auto ref = read_reference(r, FlightMode::position);
  const MinimumSnapPath path(uneven_waypoints());
  const auto s = ref->at(3.3);
  EXPECT_TRUE(s.flat);
  EXPECT_EQ(s.value.head<3>(), path.at(3.3).p_W_m);
  EXPECT_EQ(s.snap.head<3>(), path.at(3.3).s_W_mps4);
  EXPECT_EQ(s.value(3), 0.2);
  // The default stays the rest-to-rest quintic, not flat.
  json d = j;
  d["path"]["segments"] = "rest_to_rest";
  JsonReader r2(d, "problem.json", "/reference");
  EXPECT_FALSE(read_reference(r2, FlightMode::position)->at(3.3).flat);
  d["path"]["segments"] = "min_snap";
  JsonReader r3(d, "problem.json", "/reference");
  try {
    read_reference(r3, FlightMode::position);
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "problem.json: /reference/path/segments: value \"min_snap\" is not allowed: must "
                                     "be one of \"rest_to_rest\", \"minimum_snap\"");
  }
}

// ---- the quintic CSV spline ------------------------------------------------------------------

// The analytic signal: p = (sin t, cos 0.7 t, 0.5 sin(1.3 t + 0.4)), derivative of order k.
Eigen::Vector3d signal(double t, int k) {
  const double kk = static_cast<double>(k), half_pi = std::acos(0.0);
  return {std::sin(t + kk * half_pi), std::pow(0.7, k) * std::cos(0.7 * t + kk * half_pi),
          0.5 * std::pow(1.3, k) * std::sin(1.3 * t + 0.4 + kk * half_pi)};
}

QuinticSplinePath sampled(double h, double t_end) {
  std::vector<double> t;
  std::vector<Eigen::Vector3d> p;
  const int n = static_cast<int>(std::lround(t_end / h));
  for (int i = 0; i <= n; ++i) {
    t.push_back(i * h);
    p.push_back(signal(i * h, 0));
  }
  return QuinticSplinePath(t, p);
}

// The largest error of derivative k on [4, 8] (far from the natural ends), off the knots.
double max_error(const QuinticSplinePath& s, int k) {
  double e = 0.0;
  for (int i = 0; i < 400; ++i) {
    const double t = 4.0 + 4.0 * (i + 0.3183) / 400.0;
    e = std::max(e, (order_of(s.at(t), k) - signal(t, k)).norm());
  }
  return e;
}

TEST(QuinticSpline, ConvergesOnAnAnalyticSignalAtTheExpectedOrders) {
  // Interpolation by a quintic spline: derivative k has error O(h^(6-k)) away from the ends.
  const QuinticSplinePath coarse = sampled(0.2, 12.0), fine = sampled(0.1, 12.0);
  for (int k = 0; k <= 4; ++k) {
    const double order = std::log2(max_error(coarse, k) / max_error(fine, k));
    std::printf("derivative %d: max error %.3g (h = 0.2), %.3g (h = 0.1), observed order %.2f\n", k,
                max_error(coarse, k), max_error(fine, k), order);
    EXPECT_GT(order, 6 - k - 0.3) << "derivative " << k << ": " << max_error(coarse, k) << " -> " << max_error(fine, k);
  }
  EXPECT_LT(max_error(fine, 4), 3e-3);  // snap of a unit sine to 0.3 %
}

TEST(QuinticSpline, InterpolatesWithC4AndNaturalEnds) {
  std::vector<double> t = {0.0, 0.4, 1.0, 1.3, 2.5, 3.0};
  std::vector<Eigen::Vector3d> p = {{0, 0, 1}, {1, 0.5, 1.2}, {1.5, 2, 1.0}, {0.2, 2.5, 0.5}, {-1, 1, 1}, {0, 0, 1}};
  const QuinticSplinePath s(t, p);
  for (std::size_t i = 0; i < t.size(); ++i) EXPECT_LT((s.at(t[i]).p_W_m - p[i]).norm(), 1e-12) << i;
  const double e = 1e-9;
  for (std::size_t i = 1; i + 1 < t.size(); ++i)
    for (int k = 1; k <= 4; ++k) {
      const Eigen::Vector3d left = order_of(s.at(t[i] - e), k), right = order_of(s.at(t[i] + e), k);
      EXPECT_LT((left - right).norm(), 1e-4 * (1.0 + right.norm())) << "knot " << i << " order " << k;
    }
  for (int k = 3; k <= 4; ++k) {  // natural: jerk = snap = 0 at both ends
    EXPECT_LT(order_of(s.at(1e-12), k).norm(), 1e-6) << k;
    EXPECT_LT(order_of(s.at(3.0 - 1e-12), k).norm(), 1e-6) << k;
  }
  // A straight line at constant speed is reproduced exactly.
  const QuinticSplinePath line({0.0, 0.5, 2.0, 3.0}, {{0, 0, 0}, {1, 0, 0}, {4, 0, 0}, {6, 0, 0}});
  for (double x : {0.2, 1.3, 2.7}) {
    EXPECT_NEAR(line.at(x).p_W_m.x(), 2.0 * x, 1e-12);
    EXPECT_NEAR(line.at(x).v_W_mps.x(), 2.0, 1e-12);
    EXPECT_NEAR(line.at(x).s_W_mps4.x(), 0.0, 1e-9);
  }
}

TEST(QuinticSpline, CsvWithQuinticInterpolationIsFlat) {
  const std::string dir = testing::TempDir();
  {
    std::ofstream f(dir + "/smooth.csv");
    f.precision(17);  // snap from samples amplifies their rounding by about h^-4 (docs/controller.md §7.3)
    f << "time_s,x_m,y_m,z_m\n";
    for (int i = 0; i <= 120; ++i) {
      const Eigen::Vector3d p = signal(0.1 * i, 0);
      f << 0.1 * i << "," << p.x() << "," << p.y() << "," << p.z() << "\n";
    }
  }
  json j = {{"path", {{"type", "csv"}, {"file", "smooth.csv"}, {"interpolation", "quintic"}}},
            {"yaw", {{"type", "hold"}, {"value", 0.0}}}};
  JsonReader r(j, dir + "/problem.json", "/reference");
  const auto ref = read_reference(r, FlightMode::position);
  const auto s = ref->at(6.05);
  EXPECT_TRUE(s.flat);
  EXPECT_LT((s.snap.head<3>() - signal(6.05, 4)).norm(), 5e-3);
  EXPECT_LT((s.jerk.head<3>() - signal(6.05, 3)).norm(), 1e-3);
  j["path"]["interpolation"] = "cubic";  // the default: the cubic spline, not flat
  JsonReader r2(j, dir + "/problem.json", "/reference");
  EXPECT_FALSE(read_reference(r2, FlightMode::position)->at(6.05).flat);
}

// Two samples leave the natural quintic undetermined (found by the reference-CSV fuzzer as an
// uncaught std::invalid_argument): refused as bad input naming the file; three are enough.
TEST(QuinticSpline, TwoRowsAreRefusedThreeLoad) {
  const std::string path = testing::TempDir() + "/quintic_rows.csv";
  std::ofstream(path) << "time_s,x_m,y_m,z_m\n0,0,0,1\n1,1,0,1\n";
  try {
    load_path_csv_quintic(path);
    ADD_FAILURE() << "two rows accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), path + ": \"interpolation\": \"quintic\" needs at least 3 rows after the header, got 2");
  }
  std::ofstream(path) << "time_s,x_m,y_m,z_m\n0,0,0,1\n1,1,0,1\n2,1,1,1\n";
  const QuinticSplinePath three = load_path_csv_quintic(path);
  EXPECT_LT((three.at(2.0).p_W_m - Eigen::Vector3d(1.0, 1.0, 1.0)).norm(), 1e-12);
}

// The closest rows a path CSV may have (kMinPathTimeStep), with the largest jumps its coordinate
// range allows, between spacings of half a million seconds: both splines stay finite at and between
// their samples (a subnormal spacing made the cubic's slopes infinite, found by fuzz_reference_csv).
// Fails if the least spacing is made too small for that.
TEST(PathCsv, TheClosestRowsAllowedGiveFiniteSplines) {
  const double k = kMinPathTimeStep;
  const std::string path = testing::TempDir() + "/closest_rows.csv";
  {
    std::ofstream out(path);
    out << std::setprecision(17) << "time_s,x_m,y_m,z_m\n"
        << 0.0 << ",-10000,10000,-10000\n" << k << ",10000,-10000,10000\n" << 2 * k << ",-10000,10000,-10000\n"
        << 5e5 << ",10000,10000,10000\n" << 5e5 + 2 * k << ",-10000,-10000,-10000\n" << 1e6 << ",0,0,0\n";
  }
  const SplinePath cubic = load_path_csv(path);
  const QuinticSplinePath quintic = load_path_csv_quintic(path);
  const std::vector<double>& t = cubic.time_s();
  ASSERT_EQ(t.size(), 6u);
  for (std::size_t i = 0; i < t.size(); ++i) {
    for (double at : {t[i], i + 1 < t.size() ? 0.5 * (t[i] + t[i + 1]) : t[i] + 1.0}) {
      for (const PathSample& s : {cubic.at(at), quintic.at(at)}) {
        EXPECT_TRUE(s.p_W_m.allFinite() && s.v_W_mps.allFinite() && s.a_W_mps2.allFinite()) << "t = " << at;
      }
    }
  }
  // Extreme but finite: the acceleration between the close rows is of the order of 2e4 m / k^2.
  EXPECT_GT(cubic.at(1.5 * k).a_W_mps2.norm(), 0.01 * 2e4 / (k * k));
}

}  // namespace
}  // namespace quadtune
