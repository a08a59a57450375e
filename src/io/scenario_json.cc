#include "quadtune/io/scenario_json.hpp"

#include <cstdio>
#include <tuple>
#include <utility>

#include "quadtune/runtime/flight_mode.hpp"

namespace quadtune {

namespace {

// ---- The formats (core/json_format.hpp) ---------------------------------------------------------

const Range kFrequency = Range::positive(1000.0);  // rad/s
const Range kStart = Range::closed(0.0, 3600.0);   // s
const std::vector<std::string> kLoadQuantities = {"force", "torque"};
const std::vector<std::string> kLoadFrames = {"world", "body"};
const std::vector<std::string> kDrydenSeverities = {"light", "moderate", "severe"};
const std::vector<std::string> kSensedQuantities = {"position", "velocity", "attitude", "attitude_rate"};
const Range kMotorTimeConstantScale = Range::left_open(0.0, 10.0);
const Range kGeometryScale = Range::closed(0.5, 2.0);  // arm length, b, k

ObjectFormat& frequency_range(ObjectFormat& f) {
  return f.numbers("frequency_radps", 2, kFrequency, "[min, max] of the drawn frequencies, rad/s; min <= max.");
}

ObjectFormat bounded_channel_format() {
  ObjectFormat f("Bounded channel disturbances d_c = bound_c sin(w_c t + p_c), w_c and p_c drawn (sim/scenario.hpp).");
  f.numbers("bound", 4, Range::non_negative(1000.0), "Bounds of z (m/s^2), roll, pitch, yaw (rad/s^2).");
  return frequency_range(f);
}

ObjectFormat wind_format() {
  ObjectFormat f("Mean wind plus sinusoidal gusts (world frame).");
  f.numbers("mean_mps", 3, Range::closed(-100.0, 100.0), "Mean wind velocity, m/s.")
      .number("gust_amplitude_mps", Range::non_negative(100.0), "Gust amplitude, m/s.");
  return frequency_range(f);
}

ObjectFormat external_load_format() {
  return ObjectFormat("A force or torque on the body.")
      .choice("quantity", kLoadQuantities, "Force (N) or torque (N m).")
      .choice("frame", kLoadFrames, "The frame of the amplitude.")
      .numbers("amplitude", 3, Range::closed(-1e4, 1e4), "Amplitude vector, N or N m.")
      .variants("profile", "Time profile.",
                {{"constant", ObjectFormat("Constant load.")},
                 {"sine", ObjectFormat("amplitude sin(frequency t + phase).")
                              .number("frequency_radps", kFrequency, "rad/s.")
                              .number("phase_rad", Range::closed(-100.0, 100.0), "rad.")},
                 {"step", ObjectFormat("On from start_s.").number("start_s", kStart, "s.")}});
}

ObjectFormat gust_format() {
  return ObjectFormat("A 1-cosine discrete gust.")
      .numbers("amplitude_mps", 3, Range::closed(-100.0, 100.0), "Peak gust velocity, m/s.")
      .number("length_m", Range::positive(1e4), "Gust length, m.")
      .number("airspeed_mps", Range::positive(100.0), "Airspeed through the gust, m/s.")
      .number("start_s", kStart, "s.");
}

ObjectFormat dryden_format() {
  return ObjectFormat("Dryden turbulence, the low-altitude forms (MIL-F-8785C). Rule the loader also checks: "
                      "duration_s * sample_rate_hz <= 1e6.")
      .choice("severity", kDrydenSeverities, "Turbulence severity.")
      .number("altitude_m", Range::closed(3.048, 304.8), "Altitude, m (10 to 1000 ft).")
      .number("airspeed_mps", Range::positive(100.0), "m/s.")
      .number("heading_rad", Range::closed(-10.0, 10.0), "rad.")
      .number("duration_s", Range::positive(3600.0), "Length of the drawn turbulence, s.")
      .number("sample_rate_hz", Range::closed(1.0, 1e4), "Hz.");
}

ObjectFormat motor_fault_format() {
  return ObjectFormat("A motor losing efficiency.")
      .integer("motor", 1, 4, "The motor, 1 to 4.")
      .number("start_s", kStart, "s.")
      .number("efficiency", Range::closed(0.0, 1.0), "Remaining efficiency.")
      .number("ramp_s", Range::closed(0.0, 3600.0), "Ramp time, s.");
}

ObjectFormat thrust_decay_format() {
  return ObjectFormat("Thrust decaying over the flight.")
      .number("loss_per_s", Range::closed(0.0, 1.0), "Fraction lost per second.");
}

ObjectFormat sensor_format() {
  return ObjectFormat("A noisy, biased, sampled and delayed measurement.")
      .choice("quantity", kSensedQuantities, "What is measured.")
      .numbers("noise_std", 3, Range::non_negative(100.0), "Noise standard deviation (the quantity's unit).")
      .numbers("bias", 3, Range::closed(-100.0, 100.0), "Bias (the quantity's unit).")
      .number("sample_rate_hz", Range::positive(1e5), "Hz.")
      .integer("delay_ticks", 0, 1000, "Delay in control ticks.")
      .numbers("random_walk_per_sqrt_s", 3, Range::non_negative(100.0),
               "Random walk of the bias (the quantity's unit per sqrt(s)): at every sample the bias steps by "
               "N(0, (random_walk sqrt(1/sample_rate_hz))^2) per component. Absent: 0.")
      .optional();
}

ObjectFormat command_delay_format() {
  return ObjectFormat("Rotor speed commands reach the motors delay_ticks control ticks late.")
      .integer("delay_ticks", 0, 1000, "Delay in control ticks.");
}

ObjectFormat motor_time_constant_format() {
  return ObjectFormat("Each motor's time constant scaled: tau_i = tau_m scale_i.")
      .numbers("scale", 4, kMotorTimeConstantScale, "Scale of motor 1 to 4's time constant.");
}

FormatPtr make_disturbance_format() {
  return share(ObjectFormat("One disturbance of a scenario (sim/scenario.hpp).", "disturbance")
                   .variants("type", "The kind of disturbance.",
                             {{"bounded_channel", bounded_channel_format()},
                              {"wind", wind_format()},
                              {"external_load", external_load_format()},
                              {"gust", gust_format()},
                              {"dryden", dryden_format()},
                              {"motor_fault", motor_fault_format()},
                              {"thrust_decay", thrust_decay_format()},
                              {"sensor", sensor_format()},
                              {"command_delay", command_delay_format()},
                              {"motor_time_constant", motor_time_constant_format()}}));
}

FormatPtr make_scenario_format() {
  static const FormatPtr disturbance = make_disturbance_format();
  return share(ObjectFormat("A scenario: parameter errors and disturbances (sim/scenario.hpp).", "scenario")
                   .non_empty_string("name", "Name of the scenario.")
                   .integer("seed", 0, kMaxScenarioSeed, "Seed of the drawn values.")
                   .number("mass_scale", kGeometryScale,
                           "Fixed scale of the mass (true m = m_nom mass_scale (1 + U(-mass_error, mass_error))). "
                           "Absent: 1.")
                   .optional()
                   .number("mass_error", Range::closed(0.0, 0.9), "Relative mass error bound.")
                   .numbers("inertia_scale", 3, kGeometryScale,
                            "Fixed scale of each principal moment of inertia (the drawn error multiplies it). "
                            "Absent: 1.")
                   .optional()
                   .number("inertia_error", Range::closed(0.0, 0.9), "Relative inertia error bound.")
                   .numbers("com_offset_m", 3, Range::closed(-1.0, 1.0),
                            "Centre of mass offset from the rotors' centre, body frame, m. Absent: 0.")
                   .optional()
                   .number("arm_scale", kGeometryScale, "Scale of the arm length (rotor positions). Absent: 1.")
                   .optional()
                   .number("thrust_coefficient_scale", kGeometryScale, "Scale of the thrust coefficient b. Absent: 1.")
                   .optional()
                   .number("torque_coefficient_scale", kGeometryScale, "Scale of the torque coefficient k. Absent: 1.")
                   .optional()
                   .number("motor_time_constant_scale", kMotorTimeConstantScale,
                           "Scale of every motor's time constant. Absent: 1.")
                   .optional()
                   .objects("disturbances", disturbance, "May be empty."));
}

// ---- Reading ------------------------------------------------------------------------------------

// "frequency_radps": [min, max] of a drawn frequency, min <= max.
std::pair<double, double> read_frequency_range(JsonReader& r) {
  const auto w = r.numbers("frequency_radps");
  if (w[0] > w[1]) r.fail("frequency_radps", "must be [min, max] with min <= max");
  return {w[0], w[1]};
}

Eigen::Vector3d vector3(JsonReader& r, const std::string& key) {
  const auto v = r.numbers(key);
  return {v[0], v[1], v[2]};
}

BoundedChannelDisturbanceSpec read_bounded_channel(JsonReader& r) {
  BoundedChannelDisturbanceSpec d;
  const auto bound = r.numbers("bound");
  d.bound = Eigen::Vector4d(bound[0], bound[1], bound[2], bound[3]);
  std::tie(d.frequency_min_radps, d.frequency_max_radps) = read_frequency_range(r);
  return d;
}

WindSpec read_wind(JsonReader& r) {
  WindSpec w;
  w.mean_W_mps = vector3(r, "mean_mps");
  w.gust_amplitude_mps = r.number("gust_amplitude_mps");
  std::tie(w.frequency_min_radps, w.frequency_max_radps) = read_frequency_range(r);
  return w;
}

ExternalLoadSpec read_external_load(JsonReader& r) {
  ExternalLoadSpec e;
  e.quantity = r.choice("quantity") == 0 ? LoadQuantity::force : LoadQuantity::torque;
  e.frame = r.choice("frame") == 0 ? LoadFrame::world : LoadFrame::body;
  e.amplitude = vector3(r, "amplitude");
  switch (r.choice("profile")) {
    case 0:
      e.profile = LoadProfile::constant;
      break;
    case 1:
      e.profile = LoadProfile::sine;
      e.frequency_radps = r.number("frequency_radps");
      e.phase_rad = r.number("phase_rad");
      break;
    default:
      e.profile = LoadProfile::step;
      e.start_s = r.number("start_s");
      break;
  }
  return e;
}

GustSpec read_gust(JsonReader& r) {
  GustSpec g;
  g.amplitude_mps = vector3(r, "amplitude_mps");
  g.length_m = r.number("length_m");
  g.airspeed_mps = r.number("airspeed_mps");
  g.start_s = r.number("start_s");
  return g;
}

// The Dryden samples one scenario may hold, its entries together (read_scenario_spec).
constexpr double kMaxDrydenSamplesPerScenario = 4e6;

DrydenSpec read_dryden(JsonReader& r) {
  DrydenSpec d;
  const std::size_t severity = r.choice("severity");
  d.severity = severity == 0 ? DrydenSeverity::light : severity == 1 ? DrydenSeverity::moderate : DrydenSeverity::severe;
  d.altitude_m = r.number("altitude_m");
  d.airspeed_mps = r.number("airspeed_mps");
  d.heading_rad = r.number("heading_rad");
  d.duration_s = r.number("duration_s");
  d.sample_rate_hz = r.number("sample_rate_hz");
  if (d.duration_s * d.sample_rate_hz > 1e6)
    r.fail("sample_rate_hz", "duration_s * sample_rate_hz must be at most 1e6 samples");
  return d;
}

MotorFaultSpec read_motor_fault(JsonReader& r) {
  MotorFaultSpec m;
  m.motor = static_cast<int>(r.integer("motor")) - 1;
  m.start_s = r.number("start_s");
  m.efficiency = r.number("efficiency");
  m.ramp_s = r.number("ramp_s");
  return m;
}

SensorSpec read_sensor(JsonReader& r) {
  SensorSpec s;
  const std::size_t q = r.choice("quantity");
  s.quantity = q == 0 ? SensedQuantity::position
               : q == 1 ? SensedQuantity::velocity
               : q == 2 ? SensedQuantity::attitude
                        : SensedQuantity::attitude_rate;
  s.noise_std = vector3(r, "noise_std");
  s.bias = vector3(r, "bias");
  s.sample_rate_hz = r.number("sample_rate_hz");
  s.delay_ticks = static_cast<int>(r.integer("delay_ticks"));
  if (r.has("random_walk_per_sqrt_s")) s.random_walk = vector3(r, "random_walk_per_sqrt_s");
  return s;
}

CommandDelaySpec read_command_delay(JsonReader& r) {
  CommandDelaySpec c;
  c.delay_ticks = static_cast<int>(r.integer("delay_ticks"));
  return c;
}

MotorTimeConstantSpec read_motor_time_constant(JsonReader& r) {
  MotorTimeConstantSpec m;
  const auto scale = r.numbers("scale");
  m.scale = Eigen::Vector4d(scale[0], scale[1], scale[2], scale[3]);
  return m;
}

ThrustDecaySpec read_thrust_decay(JsonReader& r) {
  ThrustDecaySpec t;
  t.loss_per_s = r.number("loss_per_s");
  return t;
}

// `type` indexes the variants of make_disturbance_format().
DisturbanceSpec read_disturbance(JsonReader& r) {
  DisturbanceSpec d;
  switch (r.choice("type")) {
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
    case 8:
      d = read_command_delay(r);
      break;
    case 9:
      d = read_motor_time_constant(r);
      break;
    default:
      d = read_bounded_channel(r);
      break;
  }
  r.finish();
  return d;
}

}  // namespace

const FormatPtr& scenario_format() {
  static const FormatPtr format = make_scenario_format();
  return format;
}

FormatPtr scenario_samples_format(long max_count) {
  return share(ObjectFormat("Monte Carlo samples of one scenario spec.")
                   .object("scenario", scenario_format(), "")
                   .integer("count", 1, max_count, "Number of samples."));
}

ScenarioSpec read_scenario_spec(JsonReader& reader) {
  JsonReader r = reader.bound_to(*scenario_format());
  ScenarioSpec s;
  s.name = r.string("name");
  s.seed = static_cast<std::uint64_t>(r.integer("seed"));
  if (r.has("mass_scale")) s.mass_scale = r.number("mass_scale");
  s.mass_error = r.number("mass_error");
  if (r.has("inertia_scale")) s.inertia_scale = vector3(r, "inertia_scale");
  s.inertia_error = r.number("inertia_error");
  ParameterErrors& e = s.parameter_errors;
  if (r.has("com_offset_m")) e.com_offset_B_m = vector3(r, "com_offset_m");
  if (r.has("arm_scale")) e.arm_scale = r.number("arm_scale");
  if (r.has("thrust_coefficient_scale")) e.thrust_coefficient_scale = r.number("thrust_coefficient_scale");
  if (r.has("torque_coefficient_scale")) e.torque_coefficient_scale = r.number("torque_coefficient_scale");
  if (r.has("motor_time_constant_scale")) e.motor_time_constant_scale = r.number("motor_time_constant_scale");
  for (JsonReader d : r.objects("disturbances")) s.disturbances.push_back(read_disturbance(d));
  // The memory the Dryden series of one flight may take, all entries together: a flight as long as
  // their duration_s makes every sample (sim/scenario.hpp DrydenSeries), 24 bytes each.
  double dryden_samples = 0.0;
  for (const DisturbanceSpec& d : s.disturbances)
    if (const auto* dryden = std::get_if<DrydenSpec>(&d)) dryden_samples += dryden->duration_s * dryden->sample_rate_hz;
  if (dryden_samples > kMaxDrydenSamplesPerScenario) {
    char held[32];
    std::snprintf(held, sizeof held, "%.6g", dryden_samples);
    r.fail("disturbances", std::string("its dryden entries hold ") + held +
                               " samples in all (duration_s * sample_rate_hz summed): at most 4e6 (96 MB) per scenario");
  }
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
  nlohmann::json j = {{"type", "sensor"}, {"quantity", names[static_cast<int>(s.spec.quantity)]}, {"noise_std", array_of(s.spec.noise_std)},
          {"bias", array_of(s.spec.bias)}, {"sample_rate_hz", s.spec.sample_rate_hz}, {"delay_ticks", s.spec.delay_ticks},
          {"noise_seed", s.noise_seed}};
  if (s.walks()) {  // only then: a record without a random walk stays as it was
    j["random_walk_per_sqrt_s"] = array_of(s.spec.random_walk);
    j["walk_seed"] = s.walk_seed;
  }
  return j;
}

nlohmann::json disturbance_json(const CommandDelay& c) {
  return {{"type", "command_delay"}, {"delay_ticks", c.spec.delay_ticks}};
}

nlohmann::json disturbance_json(const MotorTimeConstantError& m) {
  return {{"type", "motor_time_constant"}, {"scale", array_of(m.spec.scale)}};
}

nlohmann::json disturbance_json(const ThrustDecay& t) { return {{"type", "thrust_decay"}, {"loss_per_s", t.spec.loss_per_s}}; }

}  // namespace

std::pair<ScenarioSpec, int> read_scenario_samples(JsonReader& reader, const std::string& key) {
  JsonReader samples = reader.object(key);
  JsonReader spec = samples.object("scenario");
  ScenarioSpec scenario = read_scenario_spec(spec);
  const int count = static_cast<int>(samples.integer("count"));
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
  const ParameterErrors& e = s.parameter_errors();
  if (!e.identity()) {  // only then: a record without them stays as it was
    j["com_offset_m"] = array_of(e.com_offset_B_m);
    j["arm_scale"] = e.arm_scale;
    j["thrust_coefficient_scale"] = e.thrust_coefficient_scale;
    j["torque_coefficient_scale"] = e.torque_coefficient_scale;
    j["motor_time_constant_scale"] = e.motor_time_constant_scale;
  }
  if (s.is_sample()) j["monte_carlo"] = {{"base_seed", s.sample_base_seed()}, {"index", s.sample_index()}};
  nlohmann::json disturbances = nlohmann::json::array();
  for (const Disturbance& d : s.disturbances())
    disturbances.push_back(std::visit([](const auto& x) { return disturbance_json(x); }, d));
  j["disturbances"] = disturbances;
  return j;
}

}  // namespace quadtune
