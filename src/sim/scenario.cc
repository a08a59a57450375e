#include "quadtune/sim/scenario.hpp"

#include <cmath>
#include <stdexcept>


namespace quadtune {

namespace {
constexpr double kTwoPi = 6.283185307179586476925286766559;

// The scale 1 + U(-error, error) of a nominal parameter.
double draw_scale(double error, ScenarioRng& rng) { return 1.0 + rng.uniform(-error, error); }
}  // namespace

std::uint64_t splitmix64(std::uint64_t x) {
  std::uint64_t z = x + 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

BoundedChannelDisturbance BoundedChannelDisturbance::realise(const BoundedChannelDisturbanceSpec& spec,
                                                             ScenarioRng& rng) {
  BoundedChannelDisturbance d;
  d.bound = spec.bound;
  for (int i = 0; i < 4; ++i) {
    d.offset(i) = rng.uniform(-0.5, 0.5);
    d.frequency_radps(i) = rng.uniform(spec.frequency_min_radps, spec.frequency_max_radps);
    d.phase_rad(i) = rng.uniform(0.0, kTwoPi);
  }
  return d;
}

Eigen::Vector4d BoundedChannelDisturbance::at(double t) const {
  // d_i = bound_i (c_i + (1 - |c_i|) sin(w_i t + p_i))
  Eigen::Vector4d d;
  for (int i = 0; i < 4; ++i)
    d(i) = bound(i) * (offset(i) + (1.0 - std::abs(offset(i))) * std::sin(frequency_radps(i) * t + phase_rad(i)));
  return d;
}

void BoundedChannelDisturbance::add_to(double t, const PlantModel& true_plant, ExternalLoad& load) const {
  const Eigen::Vector4d d = at(t);
  load.force_W_N.z() += true_plant.mass_kg * d(0);                                    // m z_ddot = ... + m d_z
  load.torque_B_Nm += true_plant.inertia_kgm2.cwiseProduct(d.tail<3>());  // I w_dot = ... + I d
}

Wind Wind::realise(const WindSpec& spec, ScenarioRng& rng) {
  Wind w;
  w.mean_W_mps = spec.mean_W_mps;
  w.gust_amplitude_mps = spec.gust_amplitude_mps;
  for (int j = 0; j < 3; ++j) {
    w.frequency_radps(j) = rng.uniform(spec.frequency_min_radps, spec.frequency_max_radps);
    w.phase_rad(j) = rng.uniform(0.0, kTwoPi);
  }
  return w;
}

Eigen::Vector3d Wind::at(double t) const {
  Eigen::Vector3d v = mean_W_mps;
  for (int j = 0; j < 3; ++j) v(j) += gust_amplitude_mps * std::sin(frequency_radps(j) * t + phase_rad(j));
  return v;
}

void Wind::add_to(double t, const PlantModel&, ExternalLoad& load) const { load.wind_W_mps += at(t); }

namespace {
// One overload per disturbance kind.
Disturbance realise_disturbance(const BoundedChannelDisturbanceSpec& spec, ScenarioRng& rng) {
  return BoundedChannelDisturbance::realise(spec, rng);
}
Disturbance realise_disturbance(const WindSpec& spec, ScenarioRng& rng) { return Wind::realise(spec, rng); }
}  // namespace

Scenario Scenario::realise(const ScenarioSpec& spec) {
  Scenario s;
  s.name_ = spec.name;
  s.seed_ = spec.seed;
  s.mass_error_ = spec.mass_error;
  s.inertia_error_ = spec.inertia_error;
  ScenarioRng rng(spec.seed);
  // Fixed draw order (scenario.hpp): mass, Ix, Iy, Iz, then the disturbances.
  s.mass_scale_ = draw_scale(spec.mass_error, rng);
  for (int i = 0; i < 3; ++i) s.inertia_scale_(i) = draw_scale(spec.inertia_error, rng);
  for (const DisturbanceSpec& d : spec.disturbances)
    s.disturbances_.push_back(std::visit([&rng](const auto& kind) { return realise_disturbance(kind, rng); }, d));
  return s;
}

Scenario Scenario::realise_sample(const ScenarioSpec& spec, int index) {
  if (index < 0) throw std::invalid_argument("Scenario::realise_sample: index must be >= 0");
  ScenarioSpec sample = spec;
  sample.seed = splitmix64(spec.seed + static_cast<std::uint64_t>(index));
  sample.name = spec.name + "#" + std::to_string(index);
  Scenario s = realise(sample);
  s.origin_ = {spec.seed, index};
  return s;
}

Scenario Scenario::nominal() { return Scenario(); }

PlantModel Scenario::true_plant(const PlantModel& nominal) const {
  PlantModel m = nominal;
  m.mass_kg *= mass_scale_;
  m.inertia_kgm2 = m.inertia_kgm2.cwiseProduct(inertia_scale_);
  return m;
}

ExternalLoad Scenario::external_load(double t, const PlantModel& true_plant) const {
  ExternalLoad load;
  for (const Disturbance& d : disturbances_) std::visit([&](const auto& x) { x.add_to(t, true_plant, load); }, d);
  return load;
}

std::vector<Scenario> realise_many(const ScenarioSpec& spec, int count) {
  if (count < 0) throw std::invalid_argument("realise_many: count must be >= 0");
  std::vector<Scenario> out;
  out.reserve(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) out.push_back(Scenario::realise_sample(spec, i));
  return out;
}

}  // namespace quadtune
