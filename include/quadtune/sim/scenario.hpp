#pragma once
// Scenarios: one seeded realisation of the plant's parameter errors and external disturbances.
// A ScenarioSpec says what to draw (io/scenario_json.hpp reads it); Scenario::realise draws it
// once, and the Scenario is then a fixed, deterministic function of time.
//
// Reproducibility: every draw comes from std::mt19937_64 seeded with the scenario's seed (its
// output is fixed by the C++ standard) and is mapped to [0, 1) as (x >> 11) * 2^-53, never through
// std::uniform_real_distribution (which differs between standard libraries). The draw order is
// fixed and independent of the drawn values: the mass scale, the three inertia scales, then each
// disturbance in order (its own realise()), then one random-walk seed per sensor in order (drawn last,
// so that the draws before it are those of the scenarios made before random walks existed). A new
// kind draws after the existing ones. Of the kinds below only the bounded channel disturbance, the
// sinusoidal wind, Dryden turbulence and sensors draw anything; the others, and the parameter errors
// beyond mass and inertia, are deterministic (a disturbance set draws their values: io/disturbance_set.hpp).
// Definitions: docs/plant.md §5.
#include <cstdint>
#include <array>
#include <mutex>
#include <memory>
#include <atomic>
#include <random>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

#include <Eigen/Core>

#include "quadtune/plant/quadrotor_dynamics.hpp"

namespace quadtune {

// The paper's lumped disturbance d, |d_i| <= delta_i, on the controller's channels [z, roll, pitch,
// yaw] (inner_channel_names(); z in m/s^2, the angles in rad/s^2).
struct BoundedChannelDisturbanceSpec {
  Eigen::Vector4d bound = Eigen::Vector4d::Zero();  // delta_i >= 0
  double frequency_min_radps = 0.5;
  double frequency_max_radps = 3.0;  // >= frequency_min_radps
};

// Wind (world frame): a mean plus a seeded sinusoidal gust per axis. It acts through the
// airframe's linear drag and the airspeed of its rotor aerodynamics (docs/plant.md §2.1), so an
// airframe with neither feels none.
struct WindSpec {
  Eigen::Vector3d mean_W_mps = Eigen::Vector3d::Zero();
  double gust_amplitude_mps = 0.0;  // >= 0, per axis
  double frequency_min_radps = 0.2;
  double frequency_max_radps = 1.0;  // >= frequency_min_radps
};

enum class LoadQuantity { force, torque };
enum class LoadFrame { world, body };
enum class LoadProfile { constant, sine, step };

// A force [N] or torque [N m] in world or body axes with a time profile (docs/plant.md §5.1):
//   constant a;  sine a sin(w t + p);  step a for t >= start_s, 0 before.
struct ExternalLoadSpec {
  LoadQuantity quantity = LoadQuantity::force;
  LoadFrame frame = LoadFrame::world;
  LoadProfile profile = LoadProfile::constant;
  Eigen::Vector3d amplitude = Eigen::Vector3d::Zero();
  double frequency_radps = 0.0;  // sine
  double phase_rad = 0.0;        // sine
  double start_s = 0.0;          // step
};

// A discrete 1 - cos gust of the wind (world axes), docs/plant.md §5.2: with s = V (t - start_s),
//   v(t) = amplitude/2 (1 - cos(2 pi s / length))  for 0 <= s <= length, 0 otherwise.
struct GustSpec {
  Eigen::Vector3d amplitude_mps = Eigen::Vector3d::Zero();
  double length_m = 10.0;      // > 0
  double airspeed_mps = 5.0;   // > 0: the speed at which the gust passes over the vehicle
  double start_s = 0.0;        // >= 0
};

enum class DrydenSeverity { light, moderate, severe };

// Dryden turbulence, MIL-F-8785C low-altitude forms (docs/plant.md §5.3), added to the wind.
struct DrydenSpec {
  DrydenSeverity severity = DrydenSeverity::light;
  double altitude_m = 10.0;        // [3.048, 304.8] (10 to 1000 ft)
  double airspeed_mps = 5.0;       // (0, 100]
  double heading_rad = 0.0;        // direction of u (the along-wind axis) in the world x-y plane
  double duration_s = 60.0;        // (0, 3600]: the series is generated once, then held
  double sample_rate_hz = 100.0;   // [1, 1e4]
};

// Motor i (0-based here, 1-based in files) loses efficiency from start_s: eta_i multiplied by
// 1 - (1 - efficiency) min(1, (t - start_s)/ramp_s) for t >= start_s (ramp_s = 0: a step).
// efficiency 0 with ramp 0 is a motor that stops. docs/plant.md §5.4.
struct MotorFaultSpec {
  int motor = 0;
  double start_s = 0.0;
  double efficiency = 1.0;  // [0, 1]
  double ramp_s = 0.0;      // >= 0
};

// Thrust-coefficient decay (battery sag): every eta_i multiplied by max(0, 1 - loss_per_s t).
struct ThrustDecaySpec {
  double loss_per_s = 0.0;  // [0, 1]
};

enum class SensedQuantity { position, velocity, attitude, attitude_rate };

// What the controller receives of one quantity of its Measurement (docs/plant.md §5.5): the true
// value delay_ticks ticks ago, sampled at sample_rate_hz (held between samples), plus bias plus
// white noise N(0, noise_std^2) per component, drawn afresh at every sample. The bias walks: at
// every sample n >= 1, bias_n = bias_{n-1} + N(0, (random_walk sqrt(1/sample_rate_hz))^2) per
// component, so its variance grows as random_walk^2 t (bias_0 = bias).
struct SensorSpec {
  SensedQuantity quantity = SensedQuantity::position;
  Eigen::Vector3d noise_std = Eigen::Vector3d::Zero();  // >= 0, in the quantity's unit
  Eigen::Vector3d bias = Eigen::Vector3d::Zero();
  double sample_rate_hz = 1000.0;  // > 0; at most the control rate is meaningful
  int delay_ticks = 0;             // [0, 1000]
  Eigen::Vector3d random_walk = Eigen::Vector3d::Zero();  // >= 0, the quantity's unit per sqrt(s)
};

// Rotor speed commands reach the motors delay_ticks control ticks late (docs/plant.md §5.4).
struct CommandDelaySpec {
  int delay_ticks = 0;  // [0, 1000]
};

// Motor i's time constant scaled: tau_i = tau_m * scale_i (docs/plant.md §5.4).
struct MotorTimeConstantSpec {
  Eigen::Vector4d scale = Eigen::Vector4d::Ones();  // each (0, 10]
};

using DisturbanceSpec = std::variant<BoundedChannelDisturbanceSpec, WindSpec, ExternalLoadSpec, GustSpec, DrydenSpec,
                                     MotorFaultSpec, ThrustDecaySpec, SensorSpec, CommandDelaySpec,
                                     MotorTimeConstantSpec>;

// The deterministic parameter errors of the true plant beyond mass and inertia (docs/plant.md §2.2):
// the centre of mass moved by com_offset_B_m (body frame) from the rotors' geometric centre, and
// the arm length, thrust coefficient b, torque coefficient k and every motor time constant scaled.
// The identity (all defaults) leaves the plant as it was, bit for bit.
struct ParameterErrors {
  Eigen::Vector3d com_offset_B_m = Eigen::Vector3d::Zero();  // each [-1, 1] m
  double arm_scale = 1.0;                 // [0.5, 2]
  double thrust_coefficient_scale = 1.0;  // [0.5, 2]
  double torque_coefficient_scale = 1.0;  // [0.5, 2]
  double motor_time_constant_scale = 1.0; // (0, 10]
  bool identity() const {
    return (com_offset_B_m.array() == 0.0).all() && arm_scale == 1.0 && thrust_coefficient_scale == 1.0 &&
           torque_coefficient_scale == 1.0 && motor_time_constant_scale == 1.0;
  }
};

struct ScenarioSpec {
  std::string name;
  std::uint64_t seed = 0;
  // true mass = m_nom mass_scale (1 + U(-mass_error, mass_error)): a fixed scale (for example 1.15
  // for a payload, or drawn by a disturbance set from any distribution) and a drawn error.
  double mass_scale = 1.0;     // [0.5, 2]
  double mass_error = 0.0;     // [0, 0.9]
  // Each principal moment i: I_i inertia_scale_i (1 + U(-inertia_error, inertia_error)), independently.
  Eigen::Vector3d inertia_scale = Eigen::Vector3d::Ones();  // each [0.5, 2]
  double inertia_error = 0.0;                               // [0, 0.9]
  ParameterErrors parameter_errors;
  std::vector<DisturbanceSpec> disturbances;
};

// Uniform draws in [0, 1) with the same bits on every platform.
class ScenarioRng {
 public:
  explicit ScenarioRng(std::uint64_t seed) : engine_(seed) {}
  double uniform01() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform01(); }
  std::uint64_t next_u64() { return engine_(); }

 private:
  std::mt19937_64 engine_;
};

// External force, torque and wind acting on the plant at one instant. The body-axis force and the
// world-axis torque are rotated with the attitude at the tick's start (Scenario::apply).
struct ExternalLoad {
  Eigen::Vector3d force_W_N = Eigen::Vector3d::Zero();
  Eigen::Vector3d torque_B_Nm = Eigen::Vector3d::Zero();
  Eigen::Vector3d wind_W_mps = Eigen::Vector3d::Zero();
  Eigen::Vector3d force_B_N = Eigen::Vector3d::Zero();
  Eigen::Vector3d torque_W_Nm = Eigen::Vector3d::Zero();
  bool rotated = false;  // force_B_N or torque_W_Nm may be non-zero
};

// A drawn bounded-channel disturbance, per channel i:
//   d_i(t) = bound_i (c_i + (1 - |c_i|) sin(w_i t + p_i)),
//   c_i ~ U(-0.5, 0.5), w_i ~ U(w_min, w_max), p_i ~ U(0, 2 pi)   (drawn in that order, per channel)
// so |d_i(t)| <= bound_i (|c_i| + 1 - |c_i|) = bound_i always.
// On the plant (true mass m, inertia I): F_ext_W.z += m d_z and M_ext_B += I .* (d_roll, d_pitch,
// d_yaw), so the disturbance enters z_ddot and w_dot as the paper's additive d (eq. 11; the angle
// channels through body rates, equal to the Euler-angle accelerations near hover).
struct BoundedChannelDisturbance {
  Eigen::Vector4d bound = Eigen::Vector4d::Zero();
  Eigen::Vector4d offset = Eigen::Vector4d::Zero();  // c_i
  Eigen::Vector4d frequency_radps = Eigen::Vector4d::Zero();
  Eigen::Vector4d phase_rad = Eigen::Vector4d::Zero();

  static BoundedChannelDisturbance realise(const BoundedChannelDisturbanceSpec& spec, ScenarioRng& rng);
  Eigen::Vector4d at(double t) const;  // d(t) on [z, roll, pitch, yaw]
  void add_to(double t, const PlantModel& true_plant, ExternalLoad& load) const;
};

// A drawn wind: per world axis j,
//   v_wind_j(t) = mean_j + a sin(w_j t + p_j),  w_j ~ U(w_min, w_max), p_j ~ U(0, 2 pi)  (in that order)
struct Wind {
  Eigen::Vector3d mean_W_mps = Eigen::Vector3d::Zero();
  double gust_amplitude_mps = 0.0;
  Eigen::Vector3d frequency_radps = Eigen::Vector3d::Zero();
  Eigen::Vector3d phase_rad = Eigen::Vector3d::Zero();

  static Wind realise(const WindSpec& spec, ScenarioRng& rng);
  Eigen::Vector3d at(double t) const;
  void add_to(double t, const PlantModel& true_plant, ExternalLoad& load) const;
};

struct ExternalLoadDisturbance {
  ExternalLoadSpec spec;
  static ExternalLoadDisturbance realise(const ExternalLoadSpec& spec, ScenarioRng&) { return {spec}; }
  Eigen::Vector3d at(double t) const;
  void add_to(double t, const PlantModel& true_plant, ExternalLoad& load) const;
};

struct Gust {
  GustSpec spec;
  static Gust realise(const GustSpec& spec, ScenarioRng&) { return {spec}; }
  Eigen::Vector3d at(double t) const;
  void add_to(double t, const PlantModel& true_plant, ExternalLoad& load) const;
};

// MIL-F-8785C low altitude (h in ft, h < 1000 ft): W20 = 15, 30, 45 kt (light, moderate, severe),
//   sigma_w = 0.1 W20,  sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4,
//   L_w = h,  L_u = L_v = h / (0.177 + 0.000823 h)^1.2,
// and the shaping filters, T = L / V:
//   H_u(s) = sigma_u sqrt(2 T / pi) / (1 + T s)
//   H_v(s) = sigma_v sqrt(T / pi) (1 + sqrt(3) T s) / (1 + T s)^2   (likewise w)
// whose outputs have the autocorrelations
//   R_u(tau) = sigma_u^2 exp(-|tau|/T),  R_v(tau) = sigma_v^2 (1 - |tau|/(2T)) exp(-|tau|/T).
// Each filter is discretised exactly at the sample period (zero-order hold of nothing: the exact
// discrete Gauss-Markov process with the filter's covariance), started from its stationary
// distribution and driven by N(0, 1) draws from mt19937_64 seeded by one draw of the scenario's
// generator; the series (DrydenSeries) is held between samples and after its end.
struct DrydenFilter {
  Eigen::Matrix2d Phi = Eigen::Matrix2d::Zero();        // state transition over one sample
  Eigen::Matrix2d Q_chol = Eigen::Matrix2d::Zero();     // Cholesky factor of the process noise
  Eigen::Matrix2d P_chol = Eigen::Matrix2d::Zero();     // Cholesky factor of the stationary covariance
  Eigen::RowVector2d C = Eigen::RowVector2d::Zero();    // output, scaled so that var = sigma^2
  // R(k samples) = C Phi^k P C^T
  double autocorrelation(int lag) const;
  Eigen::Matrix2d P = Eigen::Matrix2d::Zero();
};

// The samples of a Dryden series, made on demand: block b (kBlock samples) is made, in order, the
// first time a flight reaches it, so a flight of T s holds about T sample_rate_hz samples whatever
// duration_s is (docs/plant.md §5.3); the numbers are those of making the whole series at once.
// Flights on several threads share one series: a block once made is read without a lock.
class DrydenSeries {
 public:
  DrydenSeries(const std::array<DrydenFilter, 3>& filters, std::uint64_t noise_seed, std::size_t samples);
  std::size_t size() const { return size_; }
  const Eigen::Vector3d& operator[](std::size_t k) const;  // u, v, w of sample k < size()
  std::size_t samples_made() const;

 private:
  static constexpr std::size_t kBlock = 4096;
  void make_through(std::size_t block) const;
  std::array<DrydenFilter, 3> filters_;
  std::size_t size_ = 0;
  mutable std::mutex mutex_;
  mutable ScenarioRng noise_;
  mutable std::array<Eigen::Vector2d, 3> state_;
  mutable std::vector<std::vector<Eigen::Vector3d>> blocks_;  // ceil(size / kBlock) slots, made in order
  mutable std::atomic<std::size_t> made_{0};                   // blocks made
};

struct DrydenTurbulence {
  DrydenSpec spec;
  Eigen::Vector3d sigma_mps = Eigen::Vector3d::Zero();   // u, v, w
  Eigen::Vector3d length_m = Eigen::Vector3d::Zero();    // L_u, L_v, L_w
  std::uint64_t noise_seed = 0;
  std::array<DrydenFilter, 3> filters;
  std::shared_ptr<const DrydenSeries> series;            // one sample per 1/sample_rate_hz

  static DrydenTurbulence realise(const DrydenSpec& spec, ScenarioRng& rng);
  static DrydenFilter make_filter(bool first_order, double sigma, double T, double dt);
  Eigen::Vector3d uvw_at(double t) const;
  Eigen::Vector3d at(double t) const;  // world axes
  void add_to(double t, const PlantModel& true_plant, ExternalLoad& load) const;
};

struct MotorFault {
  MotorFaultSpec spec;
  static MotorFault realise(const MotorFaultSpec& spec, ScenarioRng&) { return {spec}; }
  double factor(double t) const;
  void add_to(double, const PlantModel&, ExternalLoad&) const {}
  void scale_efficiency(double t, Eigen::Vector4d& eta) const { eta(spec.motor) *= factor(t); }
};

struct ThrustDecay {
  ThrustDecaySpec spec;
  static ThrustDecay realise(const ThrustDecaySpec& spec, ScenarioRng&) { return {spec}; }
  double factor(double t) const;
  void add_to(double, const PlantModel&, ExternalLoad&) const {}
  void scale_efficiency(double t, Eigen::Vector4d& eta) const { eta *= factor(t); }
};

// A drawn sensor: its noise at sample n, component i, is the standard normal of the counter-based
// uniforms u(2c), u(2c+1) with c = 3n + i, u(m) = top 53 bits of splitmix64(noise_seed + m) (Box-Muller),
// so it needs no state and is the same on any thread. The random walk's increments are drawn the
// same way from walk_seed (drawn after every disturbance: Scenario::realise).
struct Sensor {
  SensorSpec spec;
  std::uint64_t noise_seed = 0;
  std::uint64_t walk_seed = 0;
  static Sensor realise(const SensorSpec& spec, ScenarioRng& rng) { return {spec, rng.next_u64(), 0}; }
  void add_to(double, const PlantModel&, ExternalLoad&) const {}
  // The index of the sample in force at tick k (control period dt): floor(k dt rate).
  long sample_index(long k, double dt) const;
  double noise(long sample, int component) const;
  bool walks() const { return (spec.random_walk.array() != 0.0).any(); }
  // The bias step of sample n >= 1, component i: random_walk_i sqrt(1/rate) times a standard normal.
  double walk_step(long sample, int component) const;
};

struct CommandDelay {
  CommandDelaySpec spec;
  static CommandDelay realise(const CommandDelaySpec& spec, ScenarioRng&) { return {spec}; }
  void add_to(double, const PlantModel&, ExternalLoad&) const {}
};

struct MotorTimeConstantError {
  MotorTimeConstantSpec spec;
  static MotorTimeConstantError realise(const MotorTimeConstantSpec& spec, ScenarioRng&) { return {spec}; }
  void add_to(double, const PlantModel&, ExternalLoad&) const {}
};

using Disturbance = std::variant<BoundedChannelDisturbance, Wind, ExternalLoadDisturbance, Gust, DrydenTurbulence,
                                 MotorFault, ThrustDecay, Sensor, CommandDelay, MotorTimeConstantError>;

class Scenario {
 public:
  static Scenario realise(const ScenarioSpec& spec);
  // Monte Carlo sample i of a spec: realised with seed splitmix64(spec.seed + i) (mod 2^64) and
  // named "<name>#<i>"; it keeps the base seed and i so that it can be replayed.
  static Scenario realise_sample(const ScenarioSpec& spec, int index);
  static Scenario nominal();  // no parameter error, no disturbance

  // The nominal plant with the drawn mass and inertia scales and the parameter errors (docs/plant.md
  // §2.2) and the motor time-constant errors (§5.4) applied.
  PlantModel true_plant(const PlantModel& nominal) const;
  // This scenario's external force, torque and wind at time t on the given true plant.
  ExternalLoad external_load(double t, const PlantModel& true_plant) const;
  // Adds external_load(t) to u (the rotor command is untouched). Any scalar: the drawn values are
  // constants, so for ceres::Jet they carry no derivative.
  template <typename T>
  void apply(double t, const PlantModel& true_plant, PlantInput<T>& u) const {
    const ExternalLoad load = external_load(t, true_plant);
    if (load.rotated) throw std::logic_error("Scenario::apply: body-axis forces or world-axis torques need the state");
    u.force_ext_W_N += load.force_W_N.template cast<T>();
    u.torque_ext_B_Nm += load.torque_B_Nm.template cast<T>();
    u.wind_W_mps += load.wind_W_mps.template cast<T>();
  }
  // As above, with body-axis forces (F_W = R F_B) and world-axis torques (M_B = R^T M_W) rotated by
  // the attitude of x (held over the tick, like every input).
  template <typename T>
  void apply(double t, const PlantModel& true_plant, const PlantState<T>& x, PlantInput<T>& u) const {
    const ExternalLoad load = external_load(t, true_plant);
    u.force_ext_W_N += load.force_W_N.template cast<T>();
    u.torque_ext_B_Nm += load.torque_B_Nm.template cast<T>();
    u.wind_W_mps += load.wind_W_mps.template cast<T>();
    if (load.rotated) {
      const Mat3<T> R = rotation_WB<T>(quaternion_WB(x));
      u.force_ext_W_N += R * load.force_B_N.template cast<T>();
      u.torque_ext_B_Nm += R.transpose() * load.torque_W_Nm.template cast<T>();
    }
  }
  std::vector<const Sensor*> sensors() const;
  // This scenario with the loop gain at the plant's input scaled by `gain` (the true thrust and
  // torque coefficients b and k times it: every rotor's thrust and torque for a command) and
  // `extra_delay_ticks` more command delay: what validate --margins flies (docs/robust.md §4).
  Scenario with_loop_changes(double gain, int extra_delay_ticks) const;
  // The command delay in control ticks: the sum of the CommandDelay kinds (docs/plant.md §5.4).
  int command_delay_ticks() const;
  // Actuator faults (MotorFault, ThrustDecay): the true plant's motor efficiencies at time t.
  bool has_actuator_faults() const;
  Eigen::Vector4d motor_efficiency(double t, const Eigen::Vector4d& healthy) const;

  // The drawn values (scales, each disturbance's c, w, p, bound): io/scenario_json.hpp writes
  // them for reports and replay.
  const std::string& name() const { return name_; }
  std::uint64_t seed() const { return seed_; }
  double mass_error() const { return mass_error_; }
  double inertia_error() const { return inertia_error_; }
  bool is_sample() const { return origin_.index >= 0; }
  std::uint64_t sample_base_seed() const { return origin_.base_seed; }
  int sample_index() const { return origin_.index; }
  double mass_scale() const { return mass_scale_; }  // true over nominal: the fixed scale times the drawn one
  const Eigen::Vector3d& inertia_scale() const { return inertia_scale_; }
  const ParameterErrors& parameter_errors() const { return parameter_errors_; }
  const std::vector<Disturbance>& disturbances() const { return disturbances_; }

 private:
  struct SampleOrigin {
    std::uint64_t base_seed = 0;
    int index = -1;  // -1: not a Monte Carlo sample
  };
  std::string name_ = "nominal";
  std::uint64_t seed_ = 0;
  double mass_error_ = 0.0;
  double inertia_error_ = 0.0;
  double mass_scale_ = 1.0;
  Eigen::Vector3d inertia_scale_ = Eigen::Vector3d::Ones();
  ParameterErrors parameter_errors_;
  std::vector<Disturbance> disturbances_;
  SampleOrigin origin_;
};

// SplitMix64 (Steele, Lea, Flood 2014): the first output of a generator whose state is x.
std::uint64_t splitmix64(std::uint64_t x);

// N scenarios for Monte Carlo: scenario i = Scenario::realise_sample(spec, i), i.e. seed
// splitmix64(spec.seed + i). count >= 0.
std::vector<Scenario> realise_many(const ScenarioSpec& spec, int count);

}  // namespace quadtune
