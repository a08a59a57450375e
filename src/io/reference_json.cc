#include "quadtune/io/reference_json.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "quadtune/io/csv.hpp"

namespace quadtune {

namespace {

// Physical sanity bounds shared by the readers.
const Range kLevel = Range::closed(-1e4, 1e4);         // a position (m) or an angle (rad)
const Range kTime = Range::non_negative(1e6);          // s
const Range kDuration = Range::positive(1e6);          // s
const Range kFrequency = Range::positive(1000.0);      // rad/s
const Range kSize = Range::positive(1000.0);           // m
const Range kAngularRate = Range::closed(-1000.0, 1000.0);  // rad/s; the sign is the direction

std::string joined(const std::array<std::string, 4>& names) {
  return names[0] + ", " + names[1] + ", " + names[2] + ", " + names[3];
}

Eigen::Vector3d vector3(JsonReader& r, const std::string& key) {
  const auto v = r.numbers(key, 3, kLevel);
  return {v[0], v[1], v[2]};
}

}  // namespace

Signal read_signal(JsonReader& r) {
  Signal signal;
  switch (r.choice("type", {"hold", "step", "sines"})) {
    case 0:
      signal = HoldSignal{r.number("value", kLevel)};
      break;
    case 1: {
      StepSignal s;
      s.from = r.number("from", kLevel);
      s.to = r.number("to", kLevel);
      s.start_s = r.number("start_s", kTime);
      s.rise_time_s = r.number("rise_time_s", kDuration);
      signal = s;
      break;
    }
    default: {
      SinesSignal s;
      s.offset = r.number("offset", kLevel);
      for (JsonReader term : r.objects("terms")) {
        SineTerm k;
        k.amplitude = term.number("amplitude", kLevel);
        k.frequency_radps = term.number("frequency_radps", kFrequency);
        k.phase_rad = term.number("phase_rad", Range::any());
        term.finish();
        s.terms.push_back(k);
      }
      if (s.terms.empty()) r.fail("terms", "must have at least one term");
      signal = s;
      break;
    }
  }
  r.finish();
  return signal;
}

Path read_path(JsonReader& r) {
  Path path;
  switch (r.choice("type", {"circle", "figure_eight", "waypoints", "csv"})) {
    case 0: {
      CirclePath c;
      c.center_W_m = vector3(r, "center_m");
      c.radius_m = r.number("radius_m", kSize);
      c.angular_rate_radps = r.number("angular_rate_radps", kAngularRate);
      c.phase_rad = r.number("phase_rad", Range::any());
      path = c;
      break;
    }
    case 1: {
      FigureEightPath f;
      f.center_W_m = vector3(r, "center_m");
      f.size_m = r.number("size_m", kSize);
      f.angular_rate_radps = r.number("angular_rate_radps", kAngularRate);
      path = f;
      break;
    }
    case 2: {
      WaypointPath w;
      for (JsonReader point : r.objects("points")) {
        Waypoint p;
        p.time_s = point.number("time_s", kTime);
        if (w.points.empty() && p.time_s != 0.0) point.fail("time_s", "the first waypoint must be at time 0");
        if (!w.points.empty() && p.time_s <= w.points.back().time_s)
          point.fail("time_s", "waypoint times must increase strictly (" + format_number(p.time_s) + " follows " +
                                   format_number(w.points.back().time_s) + ")");
        p.p_W_m = vector3(point, "position_m");
        point.finish();
        w.points.push_back(p);
      }
      if (w.points.size() < 2)
        r.fail("points", "needs at least 2 waypoints, got " + std::to_string(w.points.size()));
      path = w;
      break;
    }
    default: {
      const std::string file = r.string("file");
      if (file.empty()) r.fail("file", "must name a CSV file");
      // Relative names resolve against the directory of the JSON file that names them.
      std::filesystem::path resolved(file);
      if (resolved.is_relative()) resolved = std::filesystem::path(r.file()).parent_path() / resolved;
      // A regular file only (checked without opening it: a FIFO would block).
      std::error_code ec;
      if (!std::filesystem::is_regular_file(resolved, ec))
        r.fail("file", "cannot open \"" + resolved.string() + "\": " +
                           (std::filesystem::exists(resolved, ec) ? "not a regular file" : "no such file"));
      path = load_path_csv(resolved.string());
      break;
    }
  }
  r.finish();
  return path;
}

std::unique_ptr<Reference> read_reference(JsonReader& r, FlightMode mode) {
  const auto names = reference_channel_names(mode);
  if (r.has("path")) {
    if (mode == FlightMode::attitude)
      r.fail("path", "a path needs position mode; in attitude mode give \"channels\" " + joined(names));
    if (r.has("channels")) r.fail("channels", "give either \"channels\" or \"path\" and \"yaw\", not both");
    JsonReader path_reader = r.object("path");
    Path path = read_path(path_reader);
    JsonReader yaw_reader = r.object("yaw");
    Signal yaw = read_signal(yaw_reader);
    r.finish();
    return std::make_unique<PathReference>(std::move(path), std::move(yaw));
  }
  if (!r.has("channels") && mode == FlightMode::position)
    r.fail("channels", "missing required key (or give \"path\" and \"yaw\")");
  // Read as a sub-tree so that a key that is not a channel of this mode gets its own message.
  const nlohmann::json& channels_json = r.raw("channels");
  JsonReader channels(channels_json, r.file(), r.pointer("channels"));
  for (auto it = channels_json.begin(); it != channels_json.end(); ++it)
    if (std::find(names.begin(), names.end(), it.key()) == names.end())
      channels.fail(it.key(), std::string("not a channel in ") + to_string(mode) + " mode (the channels are " +
                                  joined(names) + ")");
  std::array<Signal, 4> signals;
  for (std::size_t i = 0; i < 4; ++i) {
    JsonReader signal_reader = channels.object(names[i]);
    signals[i] = read_signal(signal_reader);
  }
  channels.finish();
  r.finish();
  return std::make_unique<ChannelReference>(std::move(signals));
}

SplinePath load_path_csv(const std::string& path) {
  const TimeSeriesCsv table = read_time_series_csv(path, {"time_s", "x_m", "y_m", "z_m"});
  if (table.time_s.size() < 2)
    throw InputError(path + ": needs at least 2 rows after the header, got " + std::to_string(table.time_s.size()));
  std::vector<Eigen::Vector3d> p_W_m;
  for (const auto& r : table.rows) p_W_m.emplace_back(r[0], r[1], r[2]);
  return SplinePath(table.time_s, std::move(p_W_m));
}

}  // namespace quadtune
