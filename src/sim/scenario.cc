#include "quadtune/sim/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/Cholesky>

#include "quadtune/sim/distribution.hpp"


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

Eigen::Vector3d ExternalLoadDisturbance::at(double t) const {
  switch (spec.profile) {
    case LoadProfile::constant:
      return spec.amplitude;
    case LoadProfile::sine:
      return spec.amplitude * std::sin(spec.frequency_radps * t + spec.phase_rad);
    case LoadProfile::step:
      return t >= spec.start_s ? spec.amplitude : Eigen::Vector3d::Zero();
  }
  return Eigen::Vector3d::Zero();
}

void ExternalLoadDisturbance::add_to(double t, const PlantModel&, ExternalLoad& load) const {
  const Eigen::Vector3d a = at(t);
  const bool world = spec.frame == LoadFrame::world;
  if (spec.quantity == LoadQuantity::force) {
    (world ? load.force_W_N : load.force_B_N) += a;
    load.rotated = load.rotated || !world;
  } else {
    (world ? load.torque_W_Nm : load.torque_B_Nm) += a;
    load.rotated = load.rotated || world;
  }
}

Eigen::Vector3d Gust::at(double t) const {
  // v = A/2 (1 - cos(2 pi s / L)), s = V (t - t0), for 0 <= s <= L (docs/plant.md §5.2)
  const double s = spec.airspeed_mps * (t - spec.start_s);
  if (s < 0.0 || s > spec.length_m) return Eigen::Vector3d::Zero();
  return 0.5 * spec.amplitude_mps * (1.0 - std::cos(kTwoPi * s / spec.length_m));
}

void Gust::add_to(double t, const PlantModel&, ExternalLoad& load) const { load.wind_W_mps += at(t); }

double DrydenFilter::autocorrelation(int lag) const {
  Eigen::Matrix2d Phik = Eigen::Matrix2d::Identity();
  for (int i = 0; i < lag; ++i) Phik = Phik * Phi;
  return (C * Phik * P * C.transpose())(0, 0);
}

DrydenFilter DrydenTurbulence::make_filter(bool first_order, double sigma, double T, double dt) {
  DrydenFilter f;
  if (first_order) {
    // H_u = sigma sqrt(2T/pi) / (1 + T s): x_{k+1} = a x_k + sqrt(1 - a^2) n_k, var x = 1, y = sigma x.
    const double a = std::exp(-dt / T);
    f.Phi(0, 0) = a;
    f.Q_chol(0, 0) = std::sqrt(1.0 - a * a);
    f.P(0, 0) = 1.0;
    f.P_chol(0, 0) = 1.0;
    f.C(0) = sigma;
    return f;
  }
  // H_v ~ (1 + sqrt(3) T s)/(1 + T s)^2 = (1/T^2 + sqrt(3)/T s)/(s^2 + 2/T s + 1/T^2), controllable
  // canonical form; double eigenvalue l = -1/T, so e^{A t} = e^{l t} (I + t (A - l I)).
  Eigen::Matrix2d A;
  A << 0.0, 1.0, -1.0 / (T * T), -2.0 / T;
  const double l = -1.0 / T;
  const Eigen::Matrix2d N = A - l * Eigen::Matrix2d::Identity();
  f.Phi = std::exp(l * dt) * (Eigen::Matrix2d::Identity() + dt * N);
  // Q = int_0^dt g g^T, g(s) = e^{A s} B = e^{l s} (B + s N B), by Simpson's rule (smooth integrand).
  const Eigen::Vector2d B(0.0, 1.0);
  const int n = 256;
  Eigen::Matrix2d Q = Eigen::Matrix2d::Zero();
  for (int i = 0; i <= n; ++i) {
    const double s = dt * i / n;
    const Eigen::Vector2d g = std::exp(l * s) * (B + s * (N * B));
    const double w = (i == 0 || i == n) ? 1.0 : (i % 2 == 1 ? 4.0 : 2.0);
    Q += w * g * g.transpose();
  }
  Q *= dt / (3.0 * n);
  // Stationary covariance of the continuous (and so of the exactly discretised) process:
  // A P + P A^T + B B^T = 0 gives P = diag(T^3/4, T/4); then var(C0 x) = 1/T for C0 = (1/T^2, sqrt(3)/T).
  f.P << T * T * T / 4.0, 0.0, 0.0, T / 4.0;
  f.P_chol = f.P.llt().matrixL();
  f.Q_chol = Q.llt().matrixL();
  f.C << 1.0 / (T * T), std::sqrt(3.0) / T;
  f.C *= sigma * std::sqrt(T);  // var = sigma^2
  return f;
}

DrydenTurbulence DrydenTurbulence::realise(const DrydenSpec& spec, ScenarioRng& rng) {
  DrydenTurbulence d;
  d.spec = spec;
  d.noise_seed = rng.next_u64();  // the only draw from the scenario's generator
  constexpr double kFt = 0.3048, kKnot = 1852.0 / 3600.0;
  const double w20_kt = spec.severity == DrydenSeverity::light ? 15.0 : spec.severity == DrydenSeverity::moderate ? 30.0 : 45.0;
  const double h_ft = spec.altitude_m / kFt;
  const double sigma_w = 0.1 * w20_kt * kKnot;
  const double k = 0.177 + 0.000823 * h_ft;
  const double sigma_uv = sigma_w / std::pow(k, 0.4);
  const double L_uv = h_ft / std::pow(k, 1.2) * kFt;
  d.sigma_mps = Eigen::Vector3d(sigma_uv, sigma_uv, sigma_w);
  d.length_m = Eigen::Vector3d(L_uv, L_uv, h_ft * kFt);
  const double dt = 1.0 / spec.sample_rate_hz;
  for (int j = 0; j < 3; ++j)
    d.filters[static_cast<std::size_t>(j)] = make_filter(j == 0, d.sigma_mps(j), d.length_m(j) / spec.airspeed_mps, dt);
  const auto n = static_cast<std::size_t>(std::ceil(spec.duration_s * spec.sample_rate_hz)) + 1;
  d.series = std::make_shared<const DrydenSeries>(d.filters, d.noise_seed, n);
  return d;
}

DrydenSeries::DrydenSeries(const std::array<DrydenFilter, 3>& filters, std::uint64_t noise_seed, std::size_t samples)
    : filters_(filters), size_(samples), noise_(noise_seed), blocks_((samples + kBlock - 1) / kBlock) {
  for (std::size_t j = 0; j < 3; ++j) {
    const double n1 = standard_normal(noise_), n2 = standard_normal(noise_);
    state_[j] = filters_[j].P_chol * Eigen::Vector2d(n1, n2);  // stationary from the start
  }
}

const Eigen::Vector3d& DrydenSeries::operator[](std::size_t k) const {
  const std::size_t block = k / kBlock;
  if (block >= made_.load(std::memory_order_acquire)) make_through(block);
  return blocks_[block][k % kBlock];
}

std::size_t DrydenSeries::samples_made() const {
  const std::size_t made = made_.load(std::memory_order_acquire);
  return made == 0 ? 0 : (made - 1) * kBlock + blocks_[made - 1].size();
}

void DrydenSeries::make_through(std::size_t block) const {
  const std::lock_guard lock(mutex_);
  for (std::size_t b = made_.load(std::memory_order_relaxed); b <= block; ++b) {
    std::vector<Eigen::Vector3d>& out = blocks_[b];
    out.resize(std::min(kBlock, size_ - b * kBlock));
    for (Eigen::Vector3d& sample : out)
      for (std::size_t j = 0; j < 3; ++j) {
        sample(static_cast<Eigen::Index>(j)) = (filters_[j].C * state_[j])(0, 0);
        const double n1 = standard_normal(noise_), n2 = standard_normal(noise_);
        state_[j] = filters_[j].Phi * state_[j] + filters_[j].Q_chol * Eigen::Vector2d(n1, n2);
      }
    made_.store(b + 1, std::memory_order_release);
  }
}

Eigen::Vector3d DrydenTurbulence::uvw_at(double t) const {
  const double i = std::floor(std::max(t, 0.0) * spec.sample_rate_hz);
  const auto last = static_cast<double>(series->size() - 1);
  return (*series)[static_cast<std::size_t>(std::min(i, last))];
}

Eigen::Vector3d DrydenTurbulence::at(double t) const {
  // u along the heading in the horizontal plane, v to its left, w up (world z up).
  const Eigen::Vector3d g = uvw_at(t);
  const double c = std::cos(spec.heading_rad), s = std::sin(spec.heading_rad);
  return Eigen::Vector3d(c * g(0) - s * g(1), s * g(0) + c * g(1), g(2));
}

void DrydenTurbulence::add_to(double t, const PlantModel&, ExternalLoad& load) const { load.wind_W_mps += at(t); }

double MotorFault::factor(double t) const {
  if (t < spec.start_s) return 1.0;
  const double r = spec.ramp_s > 0.0 ? std::min(1.0, (t - spec.start_s) / spec.ramp_s) : 1.0;
  return 1.0 - (1.0 - spec.efficiency) * r;
}

long Sensor::sample_index(long k, double dt) const {
  return static_cast<long>(std::floor(static_cast<double>(k) * dt * spec.sample_rate_hz + 1e-9));
}

namespace {
// The standard normal of sample n, component i of a counter-based stream (docs/plant.md §5.5):
// Box-Muller of the uniforms from splitmix64(seed + 2c) and splitmix64(seed + 2c + 1), c = 3n + i.
double counter_normal(std::uint64_t seed, long sample, int component) {
  const std::uint64_t c = 3ULL * static_cast<std::uint64_t>(sample) + static_cast<std::uint64_t>(component);
  const double u1 = static_cast<double>(splitmix64(seed + 2 * c) >> 11) * 0x1.0p-53;
  const double u2 = static_cast<double>(splitmix64(seed + 2 * c + 1) >> 11) * 0x1.0p-53;
  return std::sqrt(-2.0 * std::log(1.0 - u1)) * std::cos(kTwoPi * u2);
}
}  // namespace

double Sensor::noise(long sample, int component) const { return counter_normal(noise_seed, sample, component); }

double Sensor::walk_step(long sample, int component) const {
  // bias_n - bias_{n-1} ~ N(0, (random_walk sqrt(dt_sample))^2), dt_sample = 1/rate (docs/plant.md §5.5)
  return spec.random_walk(component) * std::sqrt(1.0 / spec.sample_rate_hz) * counter_normal(walk_seed, sample, component);
}

Scenario Scenario::with_loop_changes(double gain, int extra_delay_ticks) const {
  Scenario changed = *this;
  changed.parameter_errors_.thrust_coefficient_scale *= gain;
  changed.parameter_errors_.torque_coefficient_scale *= gain;
  if (extra_delay_ticks > 0) changed.disturbances_.push_back(CommandDelay{CommandDelaySpec{extra_delay_ticks}});
  return changed;
}

int Scenario::command_delay_ticks() const {
  int ticks = 0;
  for (const Disturbance& d : disturbances_)
    if (const auto* c = std::get_if<CommandDelay>(&d)) ticks += c->spec.delay_ticks;
  return ticks;
}

std::vector<const Sensor*> Scenario::sensors() const {
  std::vector<const Sensor*> out;
  for (const Disturbance& d : disturbances_)
    if (const auto* s = std::get_if<Sensor>(&d)) out.push_back(s);
  return out;
}

double ThrustDecay::factor(double t) const { return std::max(0.0, 1.0 - spec.loss_per_s * t); }

namespace {
// One overload per disturbance kind.
Disturbance realise_disturbance(const BoundedChannelDisturbanceSpec& spec, ScenarioRng& rng) {
  return BoundedChannelDisturbance::realise(spec, rng);
}
Disturbance realise_disturbance(const WindSpec& spec, ScenarioRng& rng) { return Wind::realise(spec, rng); }
Disturbance realise_disturbance(const ExternalLoadSpec& spec, ScenarioRng& rng) {
  return ExternalLoadDisturbance::realise(spec, rng);
}
Disturbance realise_disturbance(const GustSpec& spec, ScenarioRng& rng) { return Gust::realise(spec, rng); }
Disturbance realise_disturbance(const DrydenSpec& spec, ScenarioRng& rng) { return DrydenTurbulence::realise(spec, rng); }
Disturbance realise_disturbance(const MotorFaultSpec& spec, ScenarioRng& rng) { return MotorFault::realise(spec, rng); }
Disturbance realise_disturbance(const ThrustDecaySpec& spec, ScenarioRng& rng) { return ThrustDecay::realise(spec, rng); }
Disturbance realise_disturbance(const SensorSpec& spec, ScenarioRng& rng) { return Sensor::realise(spec, rng); }
Disturbance realise_disturbance(const CommandDelaySpec& spec, ScenarioRng& rng) { return CommandDelay::realise(spec, rng); }
Disturbance realise_disturbance(const MotorTimeConstantSpec& spec, ScenarioRng& rng) {
  return MotorTimeConstantError::realise(spec, rng);
}

template <typename D>
concept ScalesEfficiency = requires(const D& d, Eigen::Vector4d& eta) { d.scale_efficiency(0.0, eta); };
}  // namespace

bool Scenario::has_actuator_faults() const {
  for (const Disturbance& d : disturbances_)
    if (std::visit([](const auto& x) { return ScalesEfficiency<std::decay_t<decltype(x)>>; }, d)) return true;
  return false;
}

Eigen::Vector4d Scenario::motor_efficiency(double t, const Eigen::Vector4d& healthy) const {
  Eigen::Vector4d eta = healthy;
  for (const Disturbance& d : disturbances_)
    std::visit(
        [&](const auto& x) {
          if constexpr (ScalesEfficiency<std::decay_t<decltype(x)>>) x.scale_efficiency(t, eta);
        },
        d);
  return eta;
}

Scenario Scenario::realise(const ScenarioSpec& spec) {
  Scenario s;
  s.name_ = spec.name;
  s.seed_ = spec.seed;
  s.mass_error_ = spec.mass_error;
  s.inertia_error_ = spec.inertia_error;
  s.parameter_errors_ = spec.parameter_errors;
  ScenarioRng rng(spec.seed);
  // Fixed draw order (scenario.hpp): mass, Ix, Iy, Iz, then the disturbances, then one random-walk
  // seed per sensor (last, so every draw before it is as it was before random walks).
  // A fixed scale of 1 (the default) multiplies the drawn one by 1: the same bits as without it.
  s.mass_scale_ = spec.mass_scale * draw_scale(spec.mass_error, rng);
  for (int i = 0; i < 3; ++i) s.inertia_scale_(i) = spec.inertia_scale(i) * draw_scale(spec.inertia_error, rng);
  for (const DisturbanceSpec& d : spec.disturbances)
    s.disturbances_.push_back(std::visit([&rng](const auto& kind) { return realise_disturbance(kind, rng); }, d));
  for (Disturbance& d : s.disturbances_)
    if (auto* sensor = std::get_if<Sensor>(&d)) sensor->walk_seed = rng.next_u64();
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
  // Parameter errors (docs/plant.md §2.2): rotor i sits at arm_scale (x_i, y_i, h) - c from the true
  // centre of mass; b, k and tau_m scaled. Each is a multiplication by 1 or a subtraction of 0 when
  // off, which changes no bit.
  const ParameterErrors& e = parameter_errors_;
  m.rotors.arm_m *= e.arm_scale;
  m.rotor_positions_B_m *= e.arm_scale;
  m.rotor_positions_B_m.row(0).array() -= e.com_offset_B_m(0);
  m.rotor_positions_B_m.row(1).array() -= e.com_offset_B_m(1);
  m.aerodynamics.rotor_hub_height_m -= e.com_offset_B_m(2);
  m.thrust_coefficient *= e.thrust_coefficient_scale;
  m.torque_coefficient *= e.torque_coefficient_scale;
  m.motor_time_constants_s *= e.motor_time_constant_scale;
  // Per-motor time-constant errors (docs/plant.md §5.4): tau_i scaled, the scales of several kinds multiplied.
  for (const Disturbance& d : disturbances_)
    if (const auto* t = std::get_if<MotorTimeConstantError>(&d))
      m.motor_time_constants_s = m.motor_time_constants_s.cwiseProduct(t->spec.scale);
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
