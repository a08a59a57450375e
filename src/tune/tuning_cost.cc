#include "quadtune/tune/tuning_cost.hpp"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <type_traits>

#include "quadtune/runtime/gain_set_file.hpp"
#include "quadtune/sim/parallel_for.hpp"
#include "quadtune/tune/jet_cost.hpp"

namespace quadtune {
namespace {

const SingleProcess kThisProcessAlone;

// Scenario results as bytes for the other processes of a job, bit for bit (they run the same
// binary on the same architecture: mpirun's processes).
class Packer {
 public:
  template <typename T>
  void put(const T& value) {
    static_assert(std::is_trivially_copyable_v<T>);
    bytes_.append(reinterpret_cast<const char*>(&value), sizeof value);
  }
  void put(const std::vector<double>& values) {
    put(static_cast<std::uint64_t>(values.size()));
    bytes_.append(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(double));
  }
  void put(const Eigen::Vector4d& v) {
    for (int i = 0; i < 4; ++i) put(v[i]);
  }
  const std::string& bytes() const { return bytes_; }

 private:
  std::string bytes_;
};

class Unpacker {
 public:
  explicit Unpacker(const std::string& bytes) : bytes_(bytes) {}
  bool done() const { return at_ == bytes_.size(); }
  template <typename T>
  void get(T& value) {
    static_assert(std::is_trivially_copyable_v<T>);
    take(&value, sizeof value);
  }
  void get(std::vector<double>& values) {
    std::uint64_t n = 0;
    get(n);
    if (n > (bytes_.size() - at_) / sizeof(double)) throw std::runtime_error("tuning: a process sent a truncated result");
    values.resize(static_cast<std::size_t>(n));
    take(values.data(), values.size() * sizeof(double));
  }
  void get(Eigen::Vector4d& v) {
    for (int i = 0; i < 4; ++i) get(v[i]);
  }

 private:
  void take(void* out, std::size_t n) {
    if (n > bytes_.size() - at_) throw std::runtime_error("tuning: a process sent a truncated result");
    std::memcpy(out, bytes_.data() + at_, n);
    at_ += n;
  }
  const std::string& bytes_;
  std::size_t at_ = 0;
};

}  // namespace

TuningCost::TuningCost(const Problem& problem, const TuningSpec& spec, int threads, const ProcessGroup* group)
    : problem_(problem), spec_(spec), threads_(std::max(1, threads)), group_(group ? group : &kThisProcessAlone) {
  scenarios_ = spec.training_scenarios();  // a scenario spec's samples or a disturbance set's scenarios
  context_.problem = &problem_;
  context_.base = &problem_.gain_set;
  context_.weights = spec.weights;
  start_ = spec.space.theta_of(problem.gain_set);
  if (spec.normalisers) {  // shared physical normalisers stated in the problem (docs/cost.md §3)
    context_.normalisers = *spec.normalisers;
    return;
  }
  // Normalisers: the starting gains' own means, so every term starts at (or, from the nominal
  // flight, near) 1 (docs/cost.md §3).
  const ControllerGains<double> start_gains = spec_.space.gains<double>(problem_.gain_set.gains, start_.data());
  if (spec.normalisers_from == NormaliserFlights::nominal_scenario) {  // one flight, on every process
    const FlightCost<double> nominal = flight_cost<double>(context_, Scenario::nominal(), start_gains);
    context_.normalisers = normalisers_from({nominal.means}, problem_.gain_set.nominal);
    return;
  }
  std::vector<FlightCost<double>> starts(scenarios_.size());
  for_my_scenarios([&](int s) {
    starts[static_cast<std::size_t>(s)] = flight_cost<double>(context_, scenarios_[static_cast<std::size_t>(s)], start_gains);
  });
  exchange(starts, nullptr);
  std::vector<FlightMeans> means;
  for (const FlightCost<double>& f : starts) means.push_back(f.means);
  context_.normalisers = normalisers_from(means, problem_.gain_set.nominal);
}

void TuningCost::for_my_scenarios(const std::function<void(int)>& body) const {
  std::vector<int> mine;
  for (int s = group_->rank(); s < scenario_count(); s += group_->size()) mine.push_back(s);
  // Each result goes to its scenario's own slot; a failing scenario's error is the lowest one's.
  parallel_for(static_cast<int>(mine.size()), threads_, [&](int i) { body(mine[static_cast<std::size_t>(i)]); });
}

void TuningCost::exchange(std::vector<FlightCost<double>>& results, std::vector<std::vector<double>>* jacobians) const {
  if (group_->size() == 1) return;
  Packer packer;
  for (int s = group_->rank(); s < scenario_count(); s += group_->size()) {
    const FlightCost<double>& r = results[static_cast<std::size_t>(s)];
    packer.put(s);
    packer.put(r.residuals);
    packer.put(r.terms);
    packer.put(r.means.track);
    packer.put(r.means.effort);
    packer.put(r.means.chatter);
    packer.put(r.crashed);
    packer.put(r.crash_time_s);
    if (jacobians) packer.put((*jacobians)[static_cast<std::size_t>(s)]);
  }
  const std::vector<std::string> shares = group_->all_gather(packer.bytes());
  for (int rank = 0; rank < group_->size(); ++rank) {
    if (rank == group_->rank()) continue;
    Unpacker in(shares[static_cast<std::size_t>(rank)]);
    while (!in.done()) {
      int s = -1;
      in.get(s);
      if (s < 0 || s >= scenario_count() || s % group_->size() != rank)
        throw std::runtime_error("tuning: process " + std::to_string(rank) + " sent scenario " + std::to_string(s) +
                                 ", which is not its own");
      FlightCost<double>& r = results[static_cast<std::size_t>(s)];
      in.get(r.residuals);
      in.get(r.terms);
      in.get(r.means.track);
      in.get(r.means.effort);
      in.get(r.means.chatter);
      in.get(r.crashed);
      in.get(r.crash_time_s);
      if (jacobians) in.get((*jacobians)[static_cast<std::size_t>(s)]);
    }
  }
}

FlightCost<double> TuningCost::scenario_flight(int s, const double* theta, std::vector<double>* jacobian) const {
  const Scenario& scenario = scenarios_[static_cast<std::size_t>(s)];
  if (jacobian == nullptr)
    return flight_cost<double>(context_, scenario, spec_.space.gains<double>(problem_.gain_set.gains, theta));
  FlightCost<double> out = flight_cost_with_jacobian(context_, scenario, spec_.space, theta, *jacobian);
  // A crashed flight's derivatives describe a divergence (they reach 1e140), not a direction to
  // improve: its residuals keep their value, but give no gradient.
  if (out.crashed) std::fill(jacobian->begin(), jacobian->end(), 0.0);
  return out;
}

void TuningCost::weigh(std::vector<FlightCost<double>>& results, std::vector<std::vector<double>>* jacobians) const {
  const auto S = static_cast<double>(scenario_count());
  std::vector<double> costs;
  for (const FlightCost<double>& r : results) costs.push_back(r.terms.total());
  const std::vector<double> w = spec_.aggregate.weights(costs);
  for (std::size_t s = 0; s < results.size(); ++s) {
    const bool mean = spec_.aggregate.measure == RiskMeasure::mean;  // 1/sqrt(S) and 1/S as such
    const double scale = mean ? 1.0 / std::sqrt(S) : std::sqrt(w[s]);
    FlightCost<double>& out = results[s];
    for (double& r : out.residuals) r *= scale;
    if (jacobians != nullptr)
      for (double& j : (*jacobians)[s]) j *= scale;
    out.terms = out.terms.scaled(mean ? 1.0 / S : w[s]);
  }
}

bool TuningCost::breaks_a_gain_rule(const double* theta) const {
  const GainSet candidate = spec_.space.apply(problem_.gain_set, std::vector<double>(theta, theta + dimension()));
  return !gain_rule_violation(candidate).empty();
}

// Every scenario costs the same penalty, already weighed by 1/S: every aggregate's J is the penalty.
FlightCost<double> TuningCost::rule_penalty() const {
  const double penalty = 2.0 * context_.weights.crash;
  FlightCost<double> r;
  r.residuals.assign(static_cast<std::size_t>(context_.residual_count()), 0.0);
  r.residuals.back() = std::sqrt(2.0 * penalty / scenario_count());
  r.terms.crash = penalty / scenario_count();
  r.crashed = true;
  return r;
}

std::vector<FlightCost<double>> TuningCost::all_residuals(const double* theta,
                                                         std::vector<std::vector<double>>* jacobians) const {
  std::vector<FlightCost<double>> results(scenarios_.size());
  if (jacobians) jacobians->assign(scenarios_.size(), {});
  if (breaks_a_gain_rule(theta)) {  // not flown: the largest crash penalty, a zero Jacobian
    for (std::size_t s = 0; s < results.size(); ++s) {
      results[s] = rule_penalty();
      if (jacobians) (*jacobians)[s].assign(results[s].residuals.size() * static_cast<std::size_t>(dimension()), 0.0);
    }
    return results;
  }
  for_my_scenarios([&](int s) {
    results[static_cast<std::size_t>(s)] =
        scenario_flight(s, theta, jacobians ? &(*jacobians)[static_cast<std::size_t>(s)] : nullptr);
  });
  exchange(results, jacobians);
  weigh(results, jacobians);
  return results;
}

Evaluation TuningCost::combine(const std::vector<FlightCost<double>>& results,
                               const std::vector<std::vector<double>>* jacobians) const {
  const auto n = static_cast<std::size_t>(dimension());
  Evaluation e;
  if (jacobians) e.gradient.assign(n, 0.0);
  for (std::size_t s = 0; s < results.size(); ++s) {  // in scenario order: the same sum on any thread count
    const FlightCost<double>& r = results[s];
    e.terms += r.terms;
    if (r.crashed) ++e.crashed;
    if (jacobians) {
      const std::vector<double>& J = (*jacobians)[s];
      for (std::size_t i = 0; i < r.residuals.size(); ++i)  // dJ/dtheta = sum_i r_i dr_i/dtheta
        for (std::size_t j = 0; j < n; ++j) e.gradient[j] += r.residuals[i] * J[i * n + j];
    }
  }
  e.cost = e.terms.total();
  if (!std::isfinite(e.cost)) {  // never hand an optimizer a NaN
    e.cost = 1e300;
    std::fill(e.gradient.begin(), e.gradient.end(), 0.0);
  }
  for (double& g : e.gradient)
    if (!std::isfinite(g)) g = 0.0;
  return e;
}

Evaluation TuningCost::evaluate_gains(const ControllerGains<double>& gains) const {
  std::vector<FlightCost<double>> results(scenarios_.size());
  for_my_scenarios([&](int s) {
    results[static_cast<std::size_t>(s)] = flight_cost<double>(context_, scenarios_[static_cast<std::size_t>(s)], gains);
  });
  exchange(results, nullptr);
  weigh(results, nullptr);
  return combine(results, nullptr);
}

Evaluation TuningCost::evaluate(const std::vector<double>& theta, bool gradient) const {
  std::vector<std::vector<double>> jacobians;
  const auto results = all_residuals(theta.data(), gradient ? &jacobians : nullptr);
  return combine(results, gradient ? &jacobians : nullptr);
}

}  // namespace quadtune
