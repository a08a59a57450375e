// The "reference" object of a problem file (io/reference_json.hpp): the JSON form gives the
// signals and paths it names, channel by channel, a CSV path from a file beside the JSON; the format
// is strict, every rejection naming the file, the JSON pointer and the rule. The signals' and
// paths' own equations are tested in tests/sim/test_reference.cc.
#include <gtest/gtest.h>

#include <filesystem>

#include "quadtune/core/strict_json.hpp"
#include "quadtune/io/reference_json.hpp"
#include "test_support.hpp"

namespace quadtune {
namespace {

using nlohmann::json;

std::unique_ptr<Reference> parse(const json& j, FlightMode mode, const std::string& file = "problem.json") {
  JsonReader r(j, file, "/reference");
  return read_reference(r, mode);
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

TEST(Reference, PositionModeChannelsAreXYZYaw) {
  const json j = {{"channels", {{"x", hold(1.0)}, {"y", hold(2.0)}, {"z", step(0.0, 3.0, 0.0, 1.0)}, {"yaw", hold(0.3)}}}};
  const auto ref = parse(j, FlightMode::position);
  EXPECT_EQ(ref->at(5.0).value, Eigen::Vector4d(1.0, 2.0, 3.0, 0.3));
}

// The CSV path is read from its file, relative to the JSON file's directory, into the spline
// through its samples (tests/sim/test_reference.cc tests the spline itself).
TEST(Reference, CsvPathIsANaturalCubicSpline) {
  const std::string file = test::write_temp_file(
      "trajectory.csv", "# a test trajectory\ntime_s,x_m,y_m,z_m\n0,0,0,1\n1,1,0.5,1.2\n2.5,1.5,2,1.0\n3,0,2.5,0.5\n");
  const std::string name = std::filesystem::path(file).filename().string();
  const auto ref = parse(with_path({{"type", "csv"}, {"file", name}}), FlightMode::position,
                         testing::TempDir() + "/problem.json");
  const SplinePath spline({0.0, 1.0, 2.5, 3.0}, {{0, 0, 1}, {1, 0.5, 1.2}, {1.5, 2, 1.0}, {0, 2.5, 0.5}});
  for (double t : {0.0, 0.2, 1.0, 1.6, 2.5, 3.0, 10.0}) {
    const PathSample expected = spline.at(t);
    EXPECT_EQ(ref->at(t).value.head<3>(), expected.p_W_m) << t;
    EXPECT_EQ(ref->at(t).rate.head<3>(), expected.v_W_mps) << t;
    EXPECT_EQ(ref->at(t).accel.head<3>(), expected.a_W_mps2) << t;
  }
  EXPECT_FALSE(ref->at(1.0).flat);
}

std::string rejection(const json& j, FlightMode mode = FlightMode::attitude) {
  return test::rejection([&] { parse(j, mode); });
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
  const std::string path = test::write_temp_file("bad_trajectory.csv", content);
  return test::rejection([&] { load_path_csv(path); }, path);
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
