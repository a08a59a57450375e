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

// Physical sanity bounds shared by the formats.
const Range kLevel = Range::closed(-1e4, 1e4);         // a position (m) or an angle (rad)
const Range kTime = Range::non_negative(1e6);          // s
const Range kDuration = Range::positive(1e6);          // s
const Range kFrequency = Range::positive(1000.0);      // rad/s
const Range kSize = Range::positive(1000.0);           // m
const Range kAngularRate = Range::closed(-1000.0, 1000.0);  // rad/s; the sign is the direction

// ---- The formats (core/json_format.hpp) ---------------------------------------------------------

FormatPtr make_signal_format() {
  const FormatPtr term = share(ObjectFormat("One sine term.")
                                   .number("amplitude", kLevel, "Amplitude A_k (m or rad).")
                                   .number("frequency_radps", kFrequency, "Frequency w_k, rad/s.")
                                   .number("phase_rad", Range::any(), "Phase p_k, rad."));
  return share(
      ObjectFormat("A scalar reference signal r(t) with analytic derivatives (sim/reference.hpp), in the channel's "
                   "unit (m or rad).",
                   "signal")
          .variants(
              "type", "Signal kind.",
              {{"hold", ObjectFormat("r(t) = value.").number("value", kLevel, "Held value.")},
               {"step", ObjectFormat("Smoothed step r(t) = from + (to - from) s((t - start_s) / rise_time_s), s the "
                                     "quintic smoothstep.")
                            .number("from", kLevel, "Value before the step.")
                            .number("to", kLevel, "Value after the step.")
                            .number("start_s", kTime, "Start of the rise, s.")
                            .number("rise_time_s", kDuration, "Rise time, s.")},
               {"sines", ObjectFormat("r(t) = offset + sum_k A_k sin(w_k t + p_k).")
                             .number("offset", kLevel, "Constant offset.")
                             .objects("terms", term, "At least one sine term.")
                             .at_least(1, "must have at least one term")}}));
}

FormatPtr make_path_format() {
  const FormatPtr point = share(ObjectFormat("One waypoint. Rule the loader also checks: the first is at time 0 and "
                                             "times increase strictly.")
                                    .number("time_s", kTime, "s.")
                                    .numbers("position_m", 3, kLevel, "World position, m (z up)."));
  return share(
      ObjectFormat("A position path p(t) (sim/reference.hpp).", "path")
          .variants("type", "Path kind.",
                    {{"circle", ObjectFormat("A horizontal circle.")
                                    .numbers("center_m", 3, kLevel, "Centre, m.")
                                    .number("radius_m", kSize, "Radius, m.")
                                    .number("angular_rate_radps", kAngularRate, "rad/s; the sign is the direction.")
                                    .number("phase_rad", Range::any(), "Starting angle, rad.")},
                     {"figure_eight", ObjectFormat("A horizontal figure eight (lemniscate of Gerono).")
                                          .numbers("center_m", 3, kLevel, "Centre, m.")
                                          .number("size_m", kSize, "Half width, m.")
                                          .number("angular_rate_radps", kAngularRate, "rad/s.")},
                     {"waypoints", ObjectFormat("A smooth spline through waypoints.")
                                       .objects("points", point, "At least 2 waypoints.")
                                       .at_least(2, "needs at least 2 waypoints, got {got}")
                                       .choice("segments", {"rest_to_rest", "minimum_snap"},
                                               "rest_to_rest (default): quintic segments at rest at every "
                                               "waypoint; minimum_snap: degree-7 segments minimising the snap "
                                               "integral, continuous to snap, flat (docs/controller.md §7.3).")
                                       .optional()},
                     {"csv", ObjectFormat("A spline through a CSV trajectory (time_s,x_m,y_m,z_m).")
                                 .string("file", "The CSV file, relative to the JSON file's directory.")
                                 .at_least(1, "must name a CSV file")
                                 .choice("interpolation", {"cubic", "quintic"},
                                         "cubic (default): natural cubic spline, C2; quintic: natural quintic "
                                         "spline, C4, with analytic jerk and snap, flat (docs/controller.md §7.3).")
                                 .optional()}}));
}

const FormatPtr& signal_format() {
  static const FormatPtr format = make_signal_format();
  return format;
}

const FormatPtr& path_format() {
  static const FormatPtr format = make_path_format();
  return format;
}

FormatPtr channels_format(FlightMode mode) {
  ObjectFormat f("One signal per reference channel.", std::string("channels_") + to_string(mode));
  for (const std::string& name : reference_channel_names(mode)) f.object(name, signal_format(), "");
  return share(std::move(f));
}

FormatPtr make_reference_format(FlightMode mode) {
  const std::string name = std::string("reference_") + to_string(mode);
  if (mode == FlightMode::attitude)
    return share(ObjectFormat("What to track: one signal per channel z, roll, pitch, yaw.", name)
                     .object("channels", channels_format(mode), ""));
  return share(ObjectFormat("What to track: {\"channels\": ...} (x, y, z, yaw) or {\"path\": PATH, \"yaw\": SIGNAL}.",
                            name)
                   .when_present("path", ObjectFormat()
                                             .object("path", path_format(), "")
                                             .object("yaw", signal_format(), "The yaw reference, rad."))
                   .when_absent("path", ObjectFormat().object("channels", channels_format(mode), "")));
}

std::string joined(const std::array<std::string, 4>& names) {
  return names[0] + ", " + names[1] + ", " + names[2] + ", " + names[3];
}

Eigen::Vector3d vector3(JsonReader& r, const std::string& key) {
  const auto v = r.numbers(key);
  return {v[0], v[1], v[2]};
}

}  // namespace

FormatPtr reference_format(FlightMode mode) {
  static const FormatPtr attitude = make_reference_format(FlightMode::attitude);
  static const FormatPtr position = make_reference_format(FlightMode::position);
  return mode == FlightMode::attitude ? attitude : position;
}

// ---- Reading ------------------------------------------------------------------------------------

Signal read_signal(JsonReader& reader) {
  JsonReader r = reader.bound_to(*signal_format());
  Signal signal;
  switch (r.choice("type")) {
    case 0:
      signal = HoldSignal{r.number("value")};
      break;
    case 1: {
      StepSignal s;
      s.from = r.number("from");
      s.to = r.number("to");
      s.start_s = r.number("start_s");
      s.rise_time_s = r.number("rise_time_s");
      signal = s;
      break;
    }
    default: {
      SinesSignal s;
      s.offset = r.number("offset");
      for (JsonReader term : r.objects("terms")) {
        SineTerm k;
        k.amplitude = term.number("amplitude");
        k.frequency_radps = term.number("frequency_radps");
        k.phase_rad = term.number("phase_rad");
        term.finish();
        s.terms.push_back(k);
      }
      signal = s;
      break;
    }
  }
  r.finish();
  return signal;
}

namespace {

Path read_waypoints(JsonReader& r) {
  WaypointPath w;
  for (JsonReader point : r.objects("points")) {
    Waypoint p;
    p.time_s = point.number("time_s");
    if (w.points.empty() && p.time_s != 0.0) point.fail("time_s", "the first waypoint must be at time 0");
    if (!w.points.empty() && p.time_s <= w.points.back().time_s)
      point.fail("time_s", "waypoint times must increase strictly (" + format_number(p.time_s) + " follows " +
                               format_number(w.points.back().time_s) + ")");
    p.p_W_m = vector3(point, "position_m");
    point.finish();
    w.points.push_back(p);
  }
  // "segments": rest_to_rest (index 0, the default) or minimum_snap (1).
  if (r.has("segments") && r.choice("segments") == 1) return MinimumSnapPath(std::move(w.points));
  return w;
}

Path read_csv_path(JsonReader& r) {
  const std::string file = r.string("file");
  // Relative names resolve against the directory of the JSON file that names them.
  std::filesystem::path resolved(file);
  if (resolved.is_relative()) resolved = std::filesystem::path(r.file()).parent_path() / resolved;
  // A regular file only (checked without opening it: a FIFO would block).
  std::error_code ec;
  if (!std::filesystem::is_regular_file(resolved, ec))
    r.fail("file", "cannot open \"" + resolved.string() + "\": " +
                       (std::filesystem::exists(resolved, ec) ? "not a regular file" : "no such file"));
  // "interpolation": cubic (index 0, the default) or quintic (1).
  if (r.has("interpolation") && r.choice("interpolation") == 1) return load_path_csv_quintic(resolved.string());
  return load_path_csv(resolved.string());
}

}  // namespace

Path read_path(JsonReader& reader) {
  JsonReader r = reader.bound_to(*path_format());
  Path path;
  switch (r.choice("type")) {
    case 0: {
      CirclePath c;
      c.center_W_m = vector3(r, "center_m");
      c.radius_m = r.number("radius_m");
      c.angular_rate_radps = r.number("angular_rate_radps");
      c.phase_rad = r.number("phase_rad");
      path = c;
      break;
    }
    case 1: {
      FigureEightPath f;
      f.center_W_m = vector3(r, "center_m");
      f.size_m = r.number("size_m");
      f.angular_rate_radps = r.number("angular_rate_radps");
      path = f;
      break;
    }
    case 2:
      path = read_waypoints(r);
      break;
    default:
      path = read_csv_path(r);
      break;
  }
  r.finish();
  return path;
}

std::unique_ptr<Reference> read_reference(JsonReader& reader, FlightMode mode) {
  JsonReader r = reader.bound_to(*reference_format(mode));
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
  // A key that is not a channel of this mode gets its own message.
  const nlohmann::json& channels_json = r.raw("channels");
  JsonReader channels = r.object("channels");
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

namespace {

std::pair<std::vector<double>, std::vector<Eigen::Vector3d>> read_path_samples(const std::string& path) {
  const TimeSeriesCsv table = read_time_series_csv(path, {"time_s", "x_m", "y_m", "z_m"});
  if (table.time_s.size() < 2)
    throw InputError(path + ": needs at least 2 rows after the header, got " + std::to_string(table.time_s.size()));
  std::vector<Eigen::Vector3d> p_W_m;
  for (const auto& r : table.rows) p_W_m.emplace_back(r[0], r[1], r[2]);
  return {table.time_s, std::move(p_W_m)};
}

}  // namespace

SplinePath load_path_csv(const std::string& path) {
  auto [time_s, p_W_m] = read_path_samples(path);
  return SplinePath(std::move(time_s), std::move(p_W_m));
}

QuinticSplinePath load_path_csv_quintic(const std::string& path) {
  auto [time_s, p_W_m] = read_path_samples(path);
  // Two samples leave the natural quintic undetermined (zero jerk and snap at both ends of one
  // segment make it any parabola through the two points): its system is singular.
  if (time_s.size() < 3)
    throw InputError(path + ": \"interpolation\": \"quintic\" needs at least 3 rows after the header, got " +
                     std::to_string(time_s.size()));
  try {
    return QuinticSplinePath(std::move(time_s), std::move(p_W_m));
  } catch (const std::invalid_argument& e) {
    throw InputError(path + ": the quintic spline through these samples cannot be solved (" + e.what() + ")");
  }
}

}  // namespace quadtune
