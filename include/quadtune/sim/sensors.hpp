#pragma once
// What the controller receives (docs/plant.md §5.5): per quantity of the Measurement, the true value
// delay_ticks ago, sampled at the sensor's rate and held between samples, plus bias and white noise
// (sim/scenario.hpp, Sensor). Before delay_ticks ticks have passed the oldest true value stands in.
// A walking bias adds, at every sample n >= 1, its step Sensor::walk_step(n, i) to the bias: when a
// tick skips samples (a sensor faster than the control rate), the skipped samples' steps are added too,
// so the bias's variance after t seconds is random_walk^2 t whatever the rates.
#include <algorithm>
#include <deque>
#include <vector>

#include "quadtune/plant/quadrotor_state.hpp"
#include "quadtune/runtime/measurement.hpp"
#include "quadtune/sim/scenario.hpp"

namespace quadtune {

template <typename T>
class SensedMeasurement {
 public:
  SensedMeasurement(const Scenario& scenario, double dt) : sensors_(scenario.sensors()), dt_(dt) {
    for (const Sensor* s : sensors_) max_delay_ = std::max(max_delay_, static_cast<std::size_t>(s->spec.delay_ticks));
    held_.resize(sensors_.size());
    last_sample_.assign(sensors_.size(), -1);
    walk_.assign(sensors_.size(), Eigen::Vector3d::Zero());
  }
  bool active() const { return !sensors_.empty(); }

  // Tick k's measurement from the true one; call once per tick, in order.
  Measurement<T> observe(long k, const Measurement<T>& truth) {
    history_.push_back(truth);
    if (history_.size() > max_delay_ + 1) history_.pop_front();
    Measurement<T> y = truth;
    for (std::size_t i = 0; i < sensors_.size(); ++i) {
      const Sensor& s = *sensors_[i];
      const long n = s.sample_index(k, dt_);
      if (n != last_sample_[i]) {
        if (s.walks())
          for (long m = std::max(last_sample_[i] + 1, 1L); m <= n; ++m)
            for (int c = 0; c < 3; ++c) walk_[i](c) += s.walk_step(m, c);
        last_sample_[i] = n;
        const std::size_t back = std::min(static_cast<std::size_t>(s.spec.delay_ticks), history_.size() - 1);
        const Measurement<T>& sampled = history_[history_.size() - 1 - back];
        Eigen::Matrix<T, 3, 1> error;
        for (int c = 0; c < 3; ++c) {
          const double bias = s.walks() ? s.spec.bias(c) + walk_[i](c) : s.spec.bias(c);
          error(c) = T(bias + s.spec.noise_std(c) * s.noise(n, c));
        }
        // A gyro errs in body rates: its error reaches the Euler-angle rates through the map of the
        // paper's eq. (4) at the true attitude (docs/plant.md §5.5).
        if (s.spec.quantity == SensedQuantity::attitude_rate)
          error = euler_rates_of_body_rates<T>(sampled.euler_rad, error);
        held_[i] = field(sampled, s.spec.quantity) + error;
      }
      field(y, s.spec.quantity) = held_[i];
    }
    return y;
  }

 private:
  template <typename M>
  static auto& field(M& m, SensedQuantity q) {
    switch (q) {
      case SensedQuantity::position:
        return m.position_W_m;
      case SensedQuantity::velocity:
        return m.velocity_W_mps;
      case SensedQuantity::attitude:
        return m.euler_rad;
      case SensedQuantity::attitude_rate:
        break;
    }
    return m.euler_rate_radps;
  }

  std::vector<const Sensor*> sensors_;
  double dt_;
  std::size_t max_delay_ = 0;
  std::deque<Measurement<T>> history_;
  std::vector<Eigen::Matrix<T, 3, 1>> held_;
  std::vector<long> last_sample_;
  std::vector<Eigen::Vector3d> walk_;  // bias_n - bias_0 of each sensor
};

}  // namespace quadtune
