#include "quadtune/io/scenario_json.hpp"

#include <tuple>
#include <utility>

#include "quadtune/runtime/flight_mode.hpp"

namespace quadtune {

namespace {

// "frequency_radps": [min, max] of a drawn frequency, each in (0, 1000] rad/s, min <= max.
std::pair<double, double> read_frequency_range(JsonReader& r) {
  const auto w = r.numbers("frequency_radps", 2, Range::positive(1000.0));
  if (w[0] > w[1]) r.fail("frequency_radps", "must be [min, max] with min <= max");
  return {w[0], w[1]};
}

BoundedChannelDisturbanceSpec read_bounded_channel(JsonReader& r) {
  BoundedChannelDisturbanceSpec d;
  const auto bound = r.numbers("bound", 4, Range::non_negative(1000.0));
  d.bound = Eigen::Vector4d(bound[0], bound[1], bound[2], bound[3]);
  std::tie(d.frequency_min_radps, d.frequency_max_radps) = read_frequency_range(r);
  return d;
}

WindSpec read_wind(JsonReader& r) {
  WindSpec w;
  const auto mean = r.numbers("mean_mps", 3, Range::closed(-100.0, 100.0));
  w.mean_W_mps = Eigen::Vector3d(mean[0], mean[1], mean[2]);
  w.gust_amplitude_mps = r.number("gust_amplitude_mps", Range::non_negative(100.0));
  std::tie(w.frequency_min_radps, w.frequency_max_radps) = read_frequency_range(r);
  return w;
}

Eigen::Vector3d vector3(JsonReader& r, const std::string& key, const Range& range) {
  const auto v = r.numbers(key, 3, range);
  return {v[0], v[1], v[2]};
}

ExternalLoadSpec read_external_load(JsonReader& r) {
  ExternalLoadSpec e;
  e.quantity = r.choice("quantity", {"force", "torque"}) == 0 ? LoadQuantity::force : LoadQuantity::torque;
  e.frame = r.choice("frame", {"world", "body"}) == 0 ? LoadFrame::world : LoadFrame::body;
  e.amplitude = vector3(r, "amplitude", Range::closed(-1e4, 1e4));
  switch (r.choice("profile", {"constant", "sine", "step"})) {
    case 0:
      e.profile = LoadProfile::constant;
      break;
    case 1:
      e.profile = LoadProfile::sine;
      e.frequency_radps = r.number("frequency_radps", Range::positive(1000.0));
      e.phase_rad = r.number("phase_rad", Range::closed(-100.0, 100.0));
      break;
    default:
      e.profile = LoadProfile::step;
      e.start_s = r.number("start_s", Range::closed(0.0, 3600.0));
      break;
  }
  return e;
}

GustSpec read_gust(JsonReader& r) {
  GustSpec g;
  g.amplitude_mps = vector3(r, "amplitude_mps", Range::closed(-100.0, 100.0));
  g.length_m = r.number("length_m", Range::positive(1e4));
  g.airspeed_mps = r.number("airspeed_mps", Range::positive(100.0));
  g.start_s = r.number("start_s", Range::closed(0.0, 3600.0));
  return g;
}

DrydenSpec read_dryden(JsonReader& r) {
  DrydenSpec d;
  const std::size_t severity = r.choice("severity", {"light", "moderate", "severe"});
  d.severity = severity == 0 ? DrydenSeverity::light : severity == 1 ? DrydenSeverity::moderate : DrydenSeverity::severe;
  d.altitude_m = r.number("altitude_m", Range::closed(3.048, 304.8));  // 10 to 1000 ft: the low-altitude forms
  d.airspeed_mps = r.number("airspeed_mps", Range::positive(100.0));
  d.heading_rad = r.number("heading_rad", Range::closed(-10.0, 10.0));
  d.duration_s = r.number("duration_s", Range::positive(3600.0));
  d.sample_rate_hz = r.number("sample_rate_hz", Range::closed(1.0, 1e4));
  if (d.duration_s * d.sample_rate_hz > 1e6)
    r.fail("sample_rate_hz", "duration_s * sample_rate_hz must be at most 1e6 samples");
  return d;
}

MotorFaultSpec read_motor_fault(JsonReader& r) {
  MotorFaultSpec m;
  m.motor = static_cast<int>(r.integer("motor", 1, 4)) - 1;
  m.start_s = r.number("start_s", Range::closed(0.0, 3600.0));
  m.efficiency = r.number("efficiency", Range::closed(0.0, 1.0));
  m.ramp_s = r.number("ramp_s", Range::closed(0.0, 3600.0));
  return m;
}

SensorSpec read_sensor(JsonReader& r) {
  SensorSpec s;
  const std::size_t q = r.choice("quantity", {"position", "velocity", "attitude", "attitude_rate"});
  s.quantity = q == 0 ? SensedQuantity::position
               : q == 1 ? SensedQuantity::velocity
               : q == 2 ? SensedQuantity::attitude
                        : SensedQuantity::attitude_rate;
  s.noise_std = vector3(r, "noise_std", Range::non_negative(100.0));
  s.bias = vector3(r, "bias", Range::closed(-100.0, 100.0));
  s.sample_rate_hz = r.number("sample_rate_hz", Range::positive(1e5));
  s.delay_ticks = static_cast<int>(r.integer("delay_ticks", 0, 1000));
  return s;
}

ThrustDecaySpec read_thrust_decay(JsonReader& r) {
  ThrustDecaySpec t;
  t.loss_per_s = r.number("loss_per_s", Range::closed(0.0, 1.0));
  return t;
}

DisturbanceSpec read_disturbance(JsonReader& r) {
  DisturbanceSpec d;
  switch (r.choice("type", {"bounded_channel", "wind", "external_load", "gust", "dryden", "motor_fault", "thrust_decay", "sensor"})) {
    case 1:
      d = read_wind(r);
      break;
    case 2:
      d = read_external_load(r);
      break;
    case 3:
      d = read_gust(r);
      break;
    case 4:
      d = read_dryden(r);
      break;
    case 5:
      d = read_motor_fault(r);
      break;
    case 6:
      d = read_thrust_decay(r);
      break;
    case 7:
      d = read_sensor(r);
      break;
    default:
      d = read_bounded_channel(r);
      break;
  }
  r.finish();
  return d;
}

}  // namespace

ScenarioSpec read_scenario_spec(JsonReader& r) {
  ScenarioSpec s;
  s.name = r.string("name");
  if (s.name.empty()) r.fail("name", "must not be empty");
  // integer() reads a long: an unsigned JSON value beyond its range must not wrap around first.
  if (r.has("seed") && r.raw("seed").is_number_unsigned() && r.raw("seed").get<std::uint64_t>() > 1ULL << 53)
    r.fail("seed", "value " + r.raw("seed").dump() + " is out of range: must be an integer in [0, " +
                       std::to_string(kMaxScenarioSeed) + "]");
  s.seed = static_cast<std::uint64_t>(r.integer("seed", 0, kMaxScenarioSeed));
  s.mass_error = r.number("mass_error", Range::closed(0.0, 0.9));
  s.inertia_error = r.number("inertia_error", Range::closed(0.0, 0.9));
  for (JsonReader d : r.objects("disturbances")) s.disturbances.push_back(read_disturbance(d));
  r.finish();
  return s;
}

namespace {

template <typename Vector>
nlohmann::json array_of(const Vector& v) {
  nlohmann::json a = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v(i));
  return a;
}

nlohmann::json disturbance_json(const BoundedChannelDisturbance& d) {
  nlohmann::json channels = nlohmann::json::array();
  for (const auto& name : inner_channel_names()) channels.push_back(name);
  return {{"type", "bounded_channel"}, {"channels", channels},
          {"bound", array_of(d.bound)},  {"offset", array_of(d.offset)},
          {"frequency_radps", array_of(d.frequency_radps)}, {"phase_rad", array_of(d.phase_rad)}};
}

nlohmann::json disturbance_json(const Wind& w) {
  return {{"type", "wind"}, {"mean_mps", array_of(w.mean_W_mps)}, {"gust_amplitude_mps", w.gust_amplitude_mps},
          {"frequency_radps", array_of(w.frequency_radps)}, {"phase_rad", array_of(w.phase_rad)}};
}

nlohmann::json disturbance_json(const ExternalLoadDisturbance& d) {
  const ExternalLoadSpec& e = d.spec;
  nlohmann::json j = {{"type", "external_load"},
                      {"quantity", e.quantity == LoadQuantity::force ? "force" : "torque"},
                      {"frame", e.frame == LoadFrame::world ? "world" : "body"},
                      {"amplitude", array_of(e.amplitude)}};
  if (e.profile == LoadProfile::constant) j["profile"] = "constant";
  if (e.profile == LoadProfile::sine) {
    j["profile"] = "sine";
    j["frequency_radps"] = e.frequency_radps;
    j["phase_rad"] = e.phase_rad;
  }
  if (e.profile == LoadProfile::step) {
    j["profile"] = "step";
    j["start_s"] = e.start_s;
  }
  return j;
}

nlohmann::json disturbance_json(const Gust& g) {
  return {{"type", "gust"}, {"amplitude_mps", array_of(g.spec.amplitude_mps)}, {"length_m", g.spec.length_m},
          {"airspeed_mps", g.spec.airspeed_mps}, {"start_s", g.spec.start_s}};
}

nlohmann::json disturbance_json(const DrydenTurbulence& d) {
  const char* severity = d.spec.severity == DrydenSeverity::light      ? "light"
                         : d.spec.severity == DrydenSeverity::moderate ? "moderate"
                                                                       : "severe";
  return {{"type", "dryden"},
          {"severity", severity},
          {"altitude_m", d.spec.altitude_m},
          {"airspeed_mps", d.spec.airspeed_mps},
          {"heading_rad", d.spec.heading_rad},
          {"duration_s", d.spec.duration_s},
          {"sample_rate_hz", d.spec.sample_rate_hz},
          {"noise_seed", d.noise_seed},
          {"sigma_uvw_mps", array_of(d.sigma_mps)},
          {"length_uvw_m", array_of(d.length_m)}};
}

nlohmann::json disturbance_json(const MotorFault& m) {
  return {{"type", "motor_fault"}, {"motor", m.spec.motor + 1}, {"start_s", m.spec.start_s},
          {"efficiency", m.spec.efficiency}, {"ramp_s", m.spec.ramp_s}};
}

nlohmann::json disturbance_json(const Sensor& s) {
  const char* names[] = {"position", "velocity", "attitude", "attitude_rate"};
  return {{"type", "sensor"}, {"quantity", names[static_cast<int>(s.spec.quantity)]}, {"noise_std", array_of(s.spec.noise_std)},
          {"bias", array_of(s.spec.bias)}, {"sample_rate_hz", s.spec.sample_rate_hz}, {"delay_ticks", s.spec.delay_ticks},
          {"noise_seed", s.noise_seed}};
}

nlohmann::json disturbance_json(const ThrustDecay& t) { return {{"type", "thrust_decay"}, {"loss_per_s", t.spec.loss_per_s}}; }

}  // namespace

std::pair<ScenarioSpec, int> read_scenario_samples(JsonReader& reader, const std::string& key, int max_count) {
  JsonReader samples = reader.object(key);
  JsonReader spec = samples.object("scenario");
  ScenarioSpec scenario = read_scenario_spec(spec);
  const int count = static_cast<int>(samples.integer("count", 1, max_count));
  samples.finish();
  return {std::move(scenario), count};
}

nlohmann::json scenario_to_json(const Scenario& s) {
  nlohmann::json j = {{"name", s.name()},
                      {"seed", s.seed()},
                      {"mass_error", s.mass_error()},
                      {"inertia_error", s.inertia_error()},
                      {"mass_scale", s.mass_scale()},
                      {"inertia_scale", array_of(s.inertia_scale())}};
  if (s.is_sample()) j["monte_carlo"] = {{"base_seed", s.sample_base_seed()}, {"index", s.sample_index()}};
  nlohmann::json disturbances = nlohmann::json::array();
  for (const Disturbance& d : s.disturbances())
    disturbances.push_back(std::visit([](const auto& x) { return disturbance_json(x); }, d));
  j["disturbances"] = disturbances;
  return j;
}

}  // namespace quadtune
