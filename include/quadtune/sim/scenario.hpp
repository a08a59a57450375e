#pragma once
// Scenarios: one seeded realisation of the plant's parameter errors and external disturbances.
// A ScenarioSpec says what to draw (io/scenario_json.hpp reads it); Scenario::realise draws it
// once, and the Scenario is then a fixed, deterministic function of time.
//
// Reproducibility: every draw comes from std::mt19937_64 seeded with the scenario's seed (its
// output is fixed by the C++ standard) and is mapped to [0, 1) as (x >> 11) * 2^-53, never through
// std::uniform_real_distribution (which differs between standard libraries). The draw order is
// fixed and independent of the drawn values: the mass scale, the three inertia scales, then each
// disturbance in order (its own realise()). A new disturbance kind draws after the existing ones.
#include <cstdint>
#include <random>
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
// airframe's linear drag, so an airframe without drag feels none.
struct WindSpec {
  Eigen::Vector3d mean_W_mps = Eigen::Vector3d::Zero();
  double gust_amplitude_mps = 0.0;  // >= 0, per axis
  double frequency_min_radps = 0.2;
  double frequency_max_radps = 1.0;  // >= frequency_min_radps
};

using DisturbanceSpec = std::variant<BoundedChannelDisturbanceSpec, WindSpec>;

struct ScenarioSpec {
  std::string name;
  std::uint64_t seed = 0;
  double mass_error = 0.0;     // true mass = m_nom (1 + U(-mass_error, mass_error)), in [0, 0.9]
  double inertia_error = 0.0;  // each principal moment independently, same form, in [0, 0.9]
  std::vector<DisturbanceSpec> disturbances;
};

// Uniform draws in [0, 1) with the same bits on every platform.
class ScenarioRng {
 public:
  explicit ScenarioRng(std::uint64_t seed) : engine_(seed) {}
  double uniform01() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform01(); }

 private:
  std::mt19937_64 engine_;
};

// External force, torque and wind acting on the plant at one instant.
struct ExternalLoad {
  Eigen::Vector3d force_W_N = Eigen::Vector3d::Zero();
  Eigen::Vector3d torque_B_Nm = Eigen::Vector3d::Zero();
  Eigen::Vector3d wind_W_mps = Eigen::Vector3d::Zero();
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

using Disturbance = std::variant<BoundedChannelDisturbance, Wind>;

class Scenario {
 public:
  static Scenario realise(const ScenarioSpec& spec);
  // Monte Carlo sample i of a spec: realised with seed splitmix64(spec.seed + i) (mod 2^64) and
  // named "<name>#<i>"; it keeps the base seed and i so that it can be replayed.
  static Scenario realise_sample(const ScenarioSpec& spec, int index);
  static Scenario nominal();  // no parameter error, no disturbance

  PlantModel true_plant(const PlantModel& nominal) const;  // mass and inertia scaled
  // This scenario's external force, torque and wind at time t on the given true plant.
  ExternalLoad external_load(double t, const PlantModel& true_plant) const;
  // Adds external_load(t) to u (the rotor command is untouched). Any scalar: the drawn values are
  // constants, so for ceres::Jet they carry no derivative.
  template <typename T>
  void apply(double t, const PlantModel& true_plant, PlantInput<T>& u) const {
    const ExternalLoad load = external_load(t, true_plant);
    u.force_ext_W_N += load.force_W_N.template cast<T>();
    u.torque_ext_B_Nm += load.torque_B_Nm.template cast<T>();
    u.wind_W_mps += load.wind_W_mps.template cast<T>();
  }

  // The drawn values (scales, each disturbance's c, w, p, bound): io/scenario_json.hpp writes
  // them for reports and replay.
  const std::string& name() const { return name_; }
  std::uint64_t seed() const { return seed_; }
  double mass_error() const { return mass_error_; }
  double inertia_error() const { return inertia_error_; }
  bool is_sample() const { return origin_.index >= 0; }
  std::uint64_t sample_base_seed() const { return origin_.base_seed; }
  int sample_index() const { return origin_.index; }
  double mass_scale() const { return mass_scale_; }
  const Eigen::Vector3d& inertia_scale() const { return inertia_scale_; }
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
  std::vector<Disturbance> disturbances_;
  SampleOrigin origin_;
};

// SplitMix64 (Steele, Lea, Flood 2014): the first output of a generator whose state is x.
std::uint64_t splitmix64(std::uint64_t x);

// N scenarios for Monte Carlo: scenario i = Scenario::realise_sample(spec, i), i.e. seed
// splitmix64(spec.seed + i). count >= 0.
std::vector<Scenario> realise_many(const ScenarioSpec& spec, int count);

}  // namespace quadtune
