// Reference trajectories: every signal and path has analytic rates and accelerations (and, for the
// flat kinds, jerks and snaps) that agree with central finite differences; known values at known
// instants; the JSON format is strict.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <numbers>

#include "quadtune/io/reference_json.hpp"
#include "quadtune/core/strict_json.hpp"

namespace quadtune {
namespace {

using nlohmann::json;

std::unique_ptr<Reference> parse(const json& j, FlightMode mode, const std::string& file = "problem.json") {
  JsonReader r(j, file, "/reference");
  return read_reference(r, mode);
}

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

json hold(double v) { return {{"type", "hold"}, {"value", v}}; }
json step(double from, double to, double start, double rise) {
  return {{"type", "step"}, {"from", from}, {"to", to}, {"start_s", start}, {"rise_time_s", rise}};
}
json sines() {  // a persistently exciting sum of three sines
  return {{"type", "sines"},
          {"offset", 0.5},
          {"terms",
           {{{"amplitude", 1.0}, {"frequency_radps", 1.0}, {"phase_rad", 0.0}},
            {{"amplitude", 0.3}, {"frequency_radps", 2.7}, {"phase_rad", 0.4}},
            {{"amplitude", 0.1}, {"frequency_radps", 6.1}, {"phase_rad", -1.2}}}}};
}
json attitude_channels() {
  return {{"channels", {{"z", step(0.0, 2.0, 1.0, 2.0)}, {"roll", sines()}, {"pitch", hold(0.1)}, {"yaw", step(0.5, -0.5, 0.0, 0.5)}}}};
}
json waypoints() {
  return {{"type", "waypoints"},
          {"points",
           {{{"time_s", 0.0}, {"position_m", {0.0, 0.0, 1.0}}},
            {{"time_s", 2.0}, {"position_m", {1.0, -2.0, 1.5}}},
            {{"time_s", 3.0}, {"position_m", {1.0, -2.0, 3.0}}}}}};
}
json with_path(const json& path) { return {{"path", path}, {"yaw", sines()}}; }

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
  const auto ref = parse(attitude_channels(), FlightMode::attitude);
  // Before, inside (both steps' transitions) and after the transitions, and across the sines.
  expect_derivatives_match(*ref, {0.1, 0.25, 0.4, 1.3, 2.0, 2.7, 3.5, 7.9});
}

TEST(Reference, StepHasKnownValues) {
  const auto ref = parse(attitude_channels(), FlightMode::attitude);
  EXPECT_EQ(ref->at(0.0).value(0), 0.0);  // z: 0 -> 2 over [1, 3]
  EXPECT_EQ(ref->at(1.0).value(0), 0.0);
  EXPECT_EQ(ref->at(1.0).rate(0), 0.0);
  EXPECT_DOUBLE_EQ(ref->at(2.0).value(0), 1.0);
  EXPECT_DOUBLE_EQ(ref->at(2.0).rate(0), 2.0 * 1.875 / 2.0);
  EXPECT_EQ(ref->at(3.0).value(0), 2.0);
  EXPECT_EQ(ref->at(3.0).accel(0), 0.0);
  EXPECT_EQ(ref->at(100.0).value(0), 2.0);
  EXPECT_EQ(ref->at(5.0).value(2), 0.1);  // pitch hold
  EXPECT_EQ(ref->at(5.0).rate(2), 0.0);
  EXPECT_EQ(ref->at(0.0).value(3), 0.5);  // yaw step starting at 0
  EXPECT_EQ(ref->at(0.5).value(3), -0.5);
}

TEST(Reference, SinesMatchStdSin) {
  const auto ref = parse(attitude_channels(), FlightMode::attitude);
  for (double t : {0.0, 0.7, 3.1, 12.0}) {
    const double expected = 0.5 + std::sin(t) + 0.3 * std::sin(2.7 * t + 0.4) + 0.1 * std::sin(6.1 * t - 1.2);
    EXPECT_NEAR(ref->at(t).value(1), expected, 1e-15);
  }
  // The paper's sin t.
  SinesSignal paper{0.0, {{1.0, 1.0, 0.0}}};
  for (double t : {0.0, 1.0, 2.5}) {
    EXPECT_EQ(paper.at(t).value, std::sin(t));
    EXPECT_EQ(paper.at(t).rate, std::cos(t));
    EXPECT_EQ(paper.at(t).accel, -std::sin(t));
  }
}

TEST(Reference, PositionModeChannelsAreXYZYaw) {
  const json j = {{"channels", {{"x", hold(1.0)}, {"y", hold(2.0)}, {"z", step(0.0, 3.0, 0.0, 1.0)}, {"yaw", hold(0.3)}}}};
  const auto ref = parse(j, FlightMode::position);
  EXPECT_EQ(ref->at(5.0).value, Eigen::Vector4d(1.0, 2.0, 3.0, 0.3));
}

TEST(Reference, CircleAndFigureEight) {
  const json circle = {{"type", "circle"}, {"center_m", {1.0, 2.0, 3.0}}, {"radius_m", 2.0},
                       {"angular_rate_radps", 0.8}, {"phase_rad", 0.0}};
  const auto c = parse(with_path(circle), FlightMode::position);
  expect_near(c->at(0.0).value.head<3>(), {3.0, 2.0, 3.0});
  expect_near(c->at(0.0).rate.head<3>(), {0.0, 1.6, 0.0});    // r w
  expect_near(c->at(0.0).accel.head<3>(), {-1.28, 0.0, 0.0});  // centripetal r w^2
  for (double t : {0.3, 4.0, 9.0}) EXPECT_NEAR((c->at(t).value.head<2>() - Eigen::Vector2d(1, 2)).norm(), 2.0, 1e-14);
  expect_derivatives_match(*c, {0.0, 0.9, 3.3, 10.0});

  const json eight = {{"type", "figure_eight"}, {"center_m", {0.0, 0.0, 1.5}}, {"size_m", 3.0}, {"angular_rate_radps", 0.5}};
  const auto e = parse(with_path(eight), FlightMode::position);
  EXPECT_EQ(e->at(0.0).value.head<3>(), Eigen::Vector3d(0.0, 0.0, 1.5));
  EXPECT_NEAR(e->at(std::numbers::pi).value(0), 3.0, 1e-14);  // w t = pi/2: the far end of the eight
  EXPECT_NEAR(e->at(std::numbers::pi).value(1), 0.0, 1e-14);
  expect_derivatives_match(*e, {0.0, 1.1, 2.9, 7.4});
}

TEST(Reference, CircleAndFigureEightJerkAndSnapInClosedForm) {
  // Circle: jerk = r w^3 (sin, -cos, 0) (|jerk| = r w^3, perpendicular to the acceleration),
  // snap = -w^2 accel. Figure-eight: each coordinate is a sine, so snap = w_k^4 (p - c) per coordinate.
  const json circle = {{"type", "circle"}, {"center_m", {1.0, 2.0, 3.0}}, {"radius_m", 2.0},
                       {"angular_rate_radps", 0.8}, {"phase_rad", 0.3}};
  const auto c = parse(with_path(circle), FlightMode::position);
  for (double t : {0.0, 1.7, 6.2}) {
    const ReferenceSample<double> s = c->at(t);
    EXPECT_TRUE(s.flat);
    EXPECT_NEAR(s.jerk.head<3>().norm(), 2.0 * 0.8 * 0.8 * 0.8, 1e-14);
    EXPECT_NEAR(s.jerk.head<3>().dot(s.accel.head<3>()), 0.0, 1e-14);
    expect_near(s.snap.head<3>(), -0.64 * s.accel.head<3>(), 1e-14);
    // Counter-clockwise: the jerk is the acceleration turned by +90 deg times w.
    expect_near(s.jerk.head<3>(), 0.8 * Eigen::Vector3d(-s.accel(1), s.accel(0), 0.0), 1e-14);
  }
  const json eight = {{"type", "figure_eight"}, {"center_m", {0.0, 0.0, 1.5}}, {"size_m", 3.0}, {"angular_rate_radps", 0.5}};
  const auto e = parse(with_path(eight), FlightMode::position);
  for (double t : {0.4, 2.2, 9.1}) {
    const ReferenceSample<double> s = e->at(t);
    EXPECT_NEAR(s.snap(0), std::pow(0.5, 4) * s.value(0), 1e-14);
    EXPECT_NEAR(s.snap(1), std::pow(1.0, 4) * s.value(1), 1e-14);
    EXPECT_NEAR(s.jerk(0), -0.25 * s.rate(0), 1e-14);  // x = a sin(w t): x''' = -w^2 x'
    EXPECT_NEAR(s.jerk(1), -1.0 * s.rate(1), 1e-14);
  }
}

TEST(Reference, OnlyKindsSmoothToSnapAreFlat) {
  // Flat: circle, figure-eight, holds and sines. Not flat (the command filter supplies the attitude
  // references' derivatives, docs/controller.md §7.1): steps, waypoints, CSV splines.
  EXPECT_TRUE(parse(with_path({{"type", "circle"}, {"center_m", {0.0, 0.0, 1.0}}, {"radius_m", 1.0},
                               {"angular_rate_radps", 1.0}, {"phase_rad", 0.0}}),
                    FlightMode::position)->at(1.0).flat);
  EXPECT_FALSE(parse(with_path(waypoints()), FlightMode::position)->at(1.0).flat);
  EXPECT_FALSE(parse({{"path", {{"type", "circle"}, {"center_m", {0.0, 0.0, 1.0}}, {"radius_m", 1.0},
                                {"angular_rate_radps", 1.0}, {"phase_rad", 0.0}}},
                      {"yaw", step(0.0, 1.0, 0.0, 1.0)}},
                     FlightMode::position)->at(1.0).flat);
  EXPECT_FALSE(parse(attitude_channels(), FlightMode::attitude)->at(1.0).flat);  // has steps
  const json smooth = {{"channels", {{"x", sines()}, {"y", hold(2.0)}, {"z", sines()}, {"yaw", hold(0.3)}}}};
  const auto r = parse(smooth, FlightMode::position);
  EXPECT_TRUE(r->at(1.0).flat);
  expect_derivatives_match(*r, {0.0, 0.8, 2.6, 5.5});
  // A sum of sines: snap = sum A w^4 sin(.), jerk = -sum A w^3 cos(.).
  const double t = 0.8;
  const double snap = std::sin(t) + 0.3 * std::pow(2.7, 4) * std::sin(2.7 * t + 0.4) +
                      0.1 * std::pow(6.1, 4) * std::sin(6.1 * t - 1.2);
  const double jerk = -std::cos(t) - 0.3 * std::pow(2.7, 3) * std::cos(2.7 * t + 0.4) -
                      0.1 * std::pow(6.1, 3) * std::cos(6.1 * t - 1.2);
  EXPECT_NEAR(r->at(t).snap(0), snap, 1e-13);
  EXPECT_NEAR(r->at(t).jerk(0), jerk, 1e-13);
}

TEST(Reference, WaypointsRestAtEveryPoint) {
  const auto ref = parse(with_path(waypoints()), FlightMode::position);
  const Eigen::Vector3d points[] = {{0.0, 0.0, 1.0}, {1.0, -2.0, 1.5}, {1.0, -2.0, 3.0}};
  const double times[] = {0.0, 2.0, 3.0};
  for (int k = 0; k < 3; ++k) {
    const auto s = ref->at(times[k]);
    EXPECT_EQ(s.value.head<3>(), points[k]) << k;
    EXPECT_EQ(s.rate.head<3>(), Eigen::Vector3d::Zero()) << k;
    EXPECT_EQ(s.accel.head<3>(), Eigen::Vector3d::Zero()) << k;
  }
  expect_near(ref->at(1.0).value.head<3>(), (points[0] + points[1]) / 2);  // mid-segment: s(1/2) = 1/2
  EXPECT_EQ(ref->at(50.0).value.head<3>(), points[2]);
  expect_derivatives_match(*ref, {0.3, 1.0, 1.7, 2.2, 2.5, 2.9, 4.0});
}

std::string write_temp(const std::string& name, const std::string& content) {
  const std::string path = testing::TempDir() + "/" + name;
  std::ofstream(path) << content;
  return path;
}

TEST(Reference, CsvPathIsANaturalCubicSpline) {
  write_temp("trajectory.csv",
             "# a test trajectory\ntime_s,x_m,y_m,z_m\n0,0,0,1\n1,1,0.5,1.2\n2.5,1.5,2,1.0\n3,0,2.5,0.5\n");
  // The CSV path is relative to the JSON file's directory.
  const auto ref = parse(with_path({{"type", "csv"}, {"file", "trajectory.csv"}}), FlightMode::position,
                         testing::TempDir() + "/problem.json");
  expect_near(ref->at(0.0).value.head<3>(), {0, 0, 1});
  expect_near(ref->at(1.0).value.head<3>(), {1, 0.5, 1.2});
  expect_near(ref->at(2.5).value.head<3>(), {1.5, 2, 1.0});
  EXPECT_NEAR(ref->at(1e-12).accel.head<3>().norm(), 0.0, 1e-9);  // natural end conditions
  EXPECT_NEAR(ref->at(3.0 - 1e-12).accel.head<3>().norm(), 0.0, 1e-9);
  EXPECT_EQ(ref->at(10.0).value.head<3>(), Eigen::Vector3d(0, 2.5, 0.5));
  expect_derivatives_match(*ref, {0.2, 0.9, 1.0, 1.6, 2.5, 2.8}, 1e-5);

  // Samples of a straight line at constant speed give exactly that line.
  const SplinePath line({0.0, 0.5, 2.0, 3.0}, {{0, 0, 0}, {1, 0, 0}, {4, 0, 0}, {6, 0, 0}});
  for (double t : {0.2, 1.3, 2.7}) {
    EXPECT_NEAR(line.at(t).p_W_m.x(), 2.0 * t, 1e-13);
    EXPECT_NEAR(line.at(t).v_W_mps.x(), 2.0, 1e-13);
    EXPECT_NEAR(line.at(t).a_W_mps2.x(), 0.0, 1e-13);
  }
}

std::string rejection(const json& j, FlightMode mode = FlightMode::attitude) {
  try {
    parse(j, mode);
  } catch (const InputError& e) {
    return e.what();
  }
  return "accepted";
}

TEST(ReferenceJson, RejectsUnknownAndMissingKeys) {
  json j = attitude_channels();
  j["channels"]["z"]["rise_s"] = 1.0;
  EXPECT_EQ(rejection(j), "problem.json: /reference/channels/z/rise_s: unknown key (check its spelling against the "
                          "format's schema)");
  j = attitude_channels();
  j["channels"]["roll"]["terms"][1].erase("phase_rad");
  EXPECT_EQ(rejection(j), "problem.json: /reference/channels/roll/terms/1/phase_rad: missing required key");
  j = attitude_channels();
  j["channels"].erase("yaw");
  EXPECT_EQ(rejection(j), "problem.json: /reference/channels/yaw: missing required key");
  j = attitude_channels();
  j["channels"]["x"] = hold(0.0);
  EXPECT_EQ(rejection(j), "problem.json: /reference/channels/x: not a channel in attitude mode (the channels are z, "
                          "roll, pitch, yaw)");
  EXPECT_EQ(rejection(json::object(), FlightMode::position),
            "problem.json: /reference/channels: missing required key (or give \"path\" and \"yaw\")");
  EXPECT_EQ(rejection({{"path", waypoints()}}, FlightMode::position), "problem.json: /reference/yaw: missing required key");
}

TEST(ReferenceJson, RejectsBadSignals) {
  json j = attitude_channels();
  j["channels"]["pitch"]["type"] = "ramp";
  EXPECT_EQ(rejection(j), "problem.json: /reference/channels/pitch/type: value \"ramp\" is not allowed: must be one of "
                          "\"hold\", \"step\", \"sines\"");
  j = attitude_channels();
  j["channels"]["z"]["rise_time_s"] = 0.0;
  EXPECT_EQ(rejection(j),
            "problem.json: /reference/channels/z/rise_time_s: value 0 is out of range: must be in (0, 1000000]");
  j = attitude_channels();
  j["channels"]["roll"]["terms"][0]["frequency_radps"] = -1.0;
  EXPECT_EQ(rejection(j), "problem.json: /reference/channels/roll/terms/0/frequency_radps: value -1 is out of range: "
                          "must be in (0, 1000]");
  j = attitude_channels();
  j["channels"]["roll"]["terms"] = json::array();
  EXPECT_EQ(rejection(j), "problem.json: /reference/channels/roll/terms: must have at least one term");
  j = attitude_channels();
  j["channels"]["yaw"]["to"] = "1";
  EXPECT_EQ(rejection(j), "problem.json: /reference/channels/yaw/to: must be a number, got string \"1\"");
}

TEST(ReferenceJson, RejectsBadPaths) {
  EXPECT_EQ(rejection(with_path(waypoints())),
            "problem.json: /reference/path: a path needs position mode; in attitude mode give \"channels\" z, roll, "
            "pitch, yaw");
  json j = with_path(waypoints());
  j["path"]["points"][2]["time_s"] = 2.0;
  EXPECT_EQ(rejection(j, FlightMode::position),
            "problem.json: /reference/path/points/2/time_s: waypoint times must increase strictly (2 follows 2)");
  j = with_path(waypoints());
  j["path"]["points"][0]["time_s"] = 0.5;
  EXPECT_EQ(rejection(j, FlightMode::position),
            "problem.json: /reference/path/points/0/time_s: the first waypoint must be at time 0");
  j = with_path(waypoints());
  j["path"]["points"] = json::array({j["path"]["points"][0]});
  EXPECT_EQ(rejection(j, FlightMode::position), "problem.json: /reference/path/points: needs at least 2 waypoints, got 1");
  j = with_path({{"type", "circle"}, {"center_m", {0, 0, 1}}, {"radius_m", 0.0}, {"angular_rate_radps", 1.0}, {"phase_rad", 0.0}});
  EXPECT_EQ(rejection(j, FlightMode::position),
            "problem.json: /reference/path/radius_m: value 0 is out of range: must be in (0, 1000]");
  j = with_path(waypoints());
  j["channels"] = attitude_channels()["channels"];
  EXPECT_EQ(rejection(j, FlightMode::position),
            "problem.json: /reference/channels: give either \"channels\" or \"path\" and \"yaw\", not both");
  EXPECT_EQ(rejection(with_path({{"type", "csv"}, {"file", "/nonexistent/t.csv"}}), FlightMode::position),
            "problem.json: /reference/path/file: cannot open \"/nonexistent/t.csv\": no such file");
  // A directory is named as such (and a FIFO would be too, without blocking on it).
  EXPECT_EQ(rejection(with_path({{"type", "csv"}, {"file", "/tmp"}}), FlightMode::position),
            "problem.json: /reference/path/file: cannot open \"/tmp\": not a regular file");
}

std::string csv_rejection(const std::string& content) {
  const auto path = write_temp("bad_trajectory.csv", content);
  try {
    load_path_csv(path);
  } catch (const InputError& e) {
    return std::string(e.what()).substr(path.size());
  }
  return "accepted";
}

TEST(ReferenceJson, RejectsBadCsvRowsWithLineAndColumn) {
  const std::string header = "time_s,x_m,y_m,z_m\n";
  EXPECT_EQ(csv_rejection("t,x,y,z\n"), ": line 1: the header must be exactly \"time_s,x_m,y_m,z_m\"");
  EXPECT_EQ(csv_rejection(header + "0,1,2\n"), ": line 2: expected 4 columns, got 3");
  EXPECT_EQ(csv_rejection(header + "0,0,0,0\n1,1,x,1\n"), ": line 3: column y_m: \"x\" is not a finite number");
  EXPECT_EQ(csv_rejection(header + "0,0,0,inf\n"), ": line 2: column z_m: \"inf\" is not a finite number");
  EXPECT_EQ(csv_rejection(header + "0.5,0,0,0\n1,0,0,0\n"), ": line 2: column time_s: the first row must be at time 0");
  EXPECT_EQ(csv_rejection(header + "0,0,0,0\n1,0,0,0\n1,0,0,0\n"),
            ": line 4: column time_s: times must increase strictly (1 follows 1)");
  EXPECT_EQ(csv_rejection(header + "0,0,0,0\n"), ": needs at least 2 rows after the header, got 1");
  EXPECT_EQ(csv_rejection(""), ": no header line: the file is empty");
}

}  // namespace
}  // namespace quadtune
