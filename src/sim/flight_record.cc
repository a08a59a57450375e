#include "quadtune/sim/flight_record.hpp"

#include <algorithm>
#include <limits>

#include <cmath>


namespace quadtune {

void FlightRecord::record(const Tick<double>& tick) {
  time_s.push_back(tick.t);
  state.push_back(tick.state);
  reference.push_back(tick.reference.value);
  inner_reference.push_back(tick.telemetry.inner_reference);
  horizontal_error.push_back(tick.telemetry.horizontal_error);
  virtual_input.push_back(tick.telemetry.virtual_input_applied);
  rotor_command.push_back(tick.telemetry.rotor_speed_cmd_radps);
  saturated_rotors.push_back(tick.telemetry.saturated_rotors);
  tilt_floor_active.push_back(tick.telemetry.tilt_floor_active ? 1 : 0);
  channel.push_back(tick.telemetry.channel);
}

namespace {

// The step metrics of one channel: when its reference moves and then rests for the last tenth of
// the flight (the n / 10 + 1 last of its n ticks), the overshoot and the last exit from the 2 % band.
void step_metrics(const std::vector<double>& value, double first_reference, const std::deque<double>& reference_tail,
                  const std::vector<double>& t, ChannelMetrics& m) {
  const std::size_t n = value.size();
  const double final_ref = reference_tail.back();
  const double step = final_ref - first_reference;
  bool rests = true;
  for (const double r : reference_tail)
    if (std::abs(r - final_ref) > 1e-9 * std::max(1.0, std::abs(step))) rests = false;
  if (std::abs(step) > 1e-6 && rests) {
    const double band = 0.02 * std::abs(step);
    double overshoot = 0.0, settle = t.front();
    for (std::size_t k = 0; k < n; ++k) {
      overshoot = std::max(overshoot, (step > 0 ? 1.0 : -1.0) * (value[k] - final_ref));
      if (std::abs(value[k] - final_ref) > band) settle = k + 1 < n ? t[k + 1] : t[k];
    }
    m.overshoot_percent = 100.0 * overshoot / std::abs(step);
    m.settling_time_s = settle;
  }
}

}  // namespace

MetricSeries::MetricSeries(FlightMode mode, long ticks, double hover_thrust_N)
    : mode_(mode), hover_thrust_N_(hover_thrust_N), channels_(mode == FlightMode::position ? 6 : 4) {
  const auto n = static_cast<std::size_t>(std::max(0L, ticks) + 1);
  time_s_.reserve(n);
  for (ChannelSums& c : channels_) c.value.reserve(n);
}

void MetricSeries::record(const Tick<double>& tick) {
  const ControllerTelemetry<double>& tm = tick.telemetry;
  double error[6], value[6], reference[6];
  for (int c = 0; c < 4; ++c) {
    error[c] = tm.channel[static_cast<std::size_t>(c)].error;
    value[c] = tm.inner_reference(c) + error[c];
    reference[c] = tm.inner_reference(c);
  }
  const Eigen::Vector4d& ref = tick.reference.value;
  double position_error_squared;
  if (mode_ == FlightMode::position) {
    for (int c = 0; c < 2; ++c) {
      error[4 + c] = tm.horizontal_error(c);
      value[4 + c] = tick.state(c);
      reference[4 + c] = ref(c);
    }
    position_error_squared = (tick.state.head<3>() - ref.head<3>()).squaredNorm();
  } else {
    const double e = tick.state(2) - ref(0);
    position_error_squared = e * e;
  }
  add(tick.t, error, value, reference, position_error_squared, tm.virtual_input_applied, tm.rotor_speed_cmd_radps,
      tm.saturated_rotors > 0, tm.tilt_floor_active);
}

void MetricSeries::add(double t, const double* error, const double* value, const double* reference,
                       double position_error_squared, const Eigen::Vector4d& virtual_input,
                       const Eigen::Vector4d& rotor_command, bool saturated, bool tilt_floor_active) {
  time_s_.push_back(t);
  const std::size_t tail = time_s_.size() / 10 + 1;  // grows by at most one a tick
  double abs_error[6];
  for (std::size_t c = 0; c < channels_.size(); ++c) {
    ChannelSums& s = channels_[c];
    s.value.push_back(value[c]);
    if (time_s_.size() == 1) s.first_reference = reference[c];
    s.reference_tail.push_back(reference[c]);
    if (s.reference_tail.size() > tail) s.reference_tail.pop_front();
    abs_error[c] = std::abs(error[c]);
  }
  sum_without_dt(abs_error, position_error_squared, virtual_input, rotor_command);
  if (time_s_.size() == 1) {
    first_t_ = t;
    std::copy(abs_error, abs_error + channels_.size(), first_abs_error_);
    first_saturated_ = saturated;
    first_tilt_floor_active_ = tilt_floor_active;
    return;
  }
  if (time_s_.size() == 2) {
    dt_ = time_s_[1] - time_s_[0];
    sum_with_dt(first_t_, first_abs_error_, first_saturated_, first_tilt_floor_active_);
  }
  sum_with_dt(t, abs_error, saturated, tilt_floor_active);
}

void MetricSeries::sum_without_dt(const double* abs_error, double position_error_squared,
                                  const Eigen::Vector4d& virtual_input, const Eigen::Vector4d& rotor_command) {
  for (std::size_t c = 0; c < channels_.size(); ++c) {
    const double e = abs_error[c];
    channels_[c].sum2 += e * e;
    channels_[c].max_abs_error = std::max(channels_[c].max_abs_error, e);
  }
  position_sum_ += position_error_squared;
  position_max_ = std::max(position_max_, std::sqrt(position_error_squared));
  const Eigen::Vector4d hover(hover_thrust_N_, 0.0, 0.0, 0.0);
  effort2_ += (virtual_input - hover).cwiseAbs2();
  if (time_s_.size() > 1) {
    const Eigen::Vector4d d = rotor_command - last_command_;
    total_variation_ += d.cwiseAbs().sum();
    squared_increments_ += d.squaredNorm();
  }
  last_command_ = rotor_command;
}

void MetricSeries::sum_with_dt(double t, const double* abs_error, bool saturated, bool tilt_floor_active) {
  for (std::size_t c = 0; c < channels_.size(); ++c) {
    const double e = abs_error[c];
    channels_[c].iae += e * dt_;
    channels_[c].itae += t * e * dt_;
  }
  if (saturated) saturation_time_s_ += dt_;
  if (tilt_floor_active) tilt_floor_time_s_ += dt_;
}

FlightMetrics compute_metrics(const FlightRecord& r, double hover_thrust_N) {
  return compute_metrics_from(r, hover_thrust_N, -std::numeric_limits<double>::infinity());
}

FlightMetrics compute_metrics_from(const FlightRecord& r, double hover_thrust_N, double from_s) {
  MetricSeries s(r.mode, static_cast<long>(r.size()), hover_thrust_N);
  s.outcome = r.outcome;
  double error[6], value[6], reference[6];
  for (std::size_t k = 0; k < r.size(); ++k) {
    if (r.time_s[k] < from_s) continue;
    for (std::size_t c = 0; c < 4; ++c) {
      error[c] = r.channel[k][c].error;
      value[c] = r.inner_reference[k](static_cast<int>(c)) + error[c];
      reference[c] = r.inner_reference[k](static_cast<int>(c));
    }
    double position_error_squared;
    if (r.mode == FlightMode::position) {
      for (int c = 0; c < 2; ++c) {
        error[4 + c] = r.horizontal_error[k](c);
        value[4 + c] = r.state[k](c);
        reference[4 + c] = r.reference[k](c);
      }
      position_error_squared = (r.state[k].head<3>() - r.reference[k].head<3>()).squaredNorm();
    } else {
      const double e = r.state[k](2) - r.reference[k](0);
      position_error_squared = e * e;
    }
    s.add(r.time_s[k], error, value, reference, position_error_squared, r.virtual_input[k], r.rotor_command[k],
          r.saturated_rotors[k] > 0, r.tilt_floor_active[k] != 0);
  }
  return compute_metrics(s);
}

FlightMetrics compute_metrics(const MetricSeries& r) {
  // A one-tick flight has dt = 0: its iae, itae and times stay 0, as summing e * 0 would leave them.
  FlightMetrics m;
  const std::size_t n = r.time_s_.size();
  m.crashed = r.outcome.crashed;
  m.crash_time_s = r.outcome.crash_time_s;
  m.crash_reason = r.outcome.crash_reason;
  if (n == 0) return m;
  const double dt = r.dt_;
  m.duration_s = r.time_s_.back() - r.time_s_.front() + dt;

  m.channel_names = {"z", "roll", "pitch", "yaw"};
  if (r.mode_ == FlightMode::position) m.channel_names.insert(m.channel_names.end(), {"x", "y"});
  for (const MetricSeries::ChannelSums& s : r.channels_) {
    ChannelMetrics c;
    c.rms_error = std::sqrt(s.sum2 / static_cast<double>(n));
    c.max_abs_error = s.max_abs_error;
    c.iae = s.iae;
    c.itae = s.itae;
    step_metrics(s.value, s.first_reference, s.reference_tail, r.time_s_, c);
    m.channel.push_back(c);
  }
  m.position_max_error_m = r.position_max_;
  m.position_rms_error_m = std::sqrt(r.position_sum_ / static_cast<double>(n));
  m.saturation_time_s = r.saturation_time_s_;
  m.tilt_floor_time_s = r.tilt_floor_time_s_;
  m.control_effort_rms = (r.effort2_ / static_cast<double>(n)).cwiseSqrt();
  m.chattering_total_variation = r.total_variation_ / m.duration_s;
  m.chattering_mean_squared_increment = n > 1 ? r.squared_increments_ / (4.0 * static_cast<double>(n - 1)) : 0.0;
  return m;
}

Eigen::Vector4d effort_above_feedforward_rms(const FlightRecord& r, const Eigen::Vector4d& nominal_c,
                                             double gravity_mps2, double from_s) {
  const std::size_t n = r.size();
  Eigen::Vector4d sum = Eigen::Vector4d::Zero();
  long count = 0;
  if (n < 3) return sum;
  const double dt = r.time_s[1] - r.time_s[0];
  const Eigen::Vector4d f_nom(-gravity_mps2, 0.0, 0.0, 0.0);
  for (std::size_t k = 0; k < n; ++k) {
    if (r.time_s[k] < from_s) continue;
    const std::size_t mid = std::clamp<std::size_t>(k, 1, n - 2);  // one-sided at the ends
    const Eigen::Vector4d ddr =
        (r.inner_reference[mid + 1] - 2.0 * r.inner_reference[mid] + r.inner_reference[mid - 1]) / (dt * dt);
    const Eigen::Vector4d u_ff = nominal_c.cwiseProduct(ddr - f_nom);
    sum += (r.virtual_input[k] - u_ff).cwiseAbs2();
    ++count;
  }
  return count > 0 ? Eigen::Vector4d((sum / static_cast<double>(count)).cwiseSqrt()) : sum;
}

double position_rms_error_after(const FlightRecord& r, double from_s) {
  double sum = 0.0;
  long count = 0;
  for (std::size_t k = 0; k < r.size(); ++k) {
    if (r.time_s[k] < from_s) continue;
    const double e2 = r.mode == FlightMode::position ? (r.state[k].head<3>() - r.reference[k].head<3>()).squaredNorm()
                                                     : std::pow(r.state[k](2) - r.reference[k](0), 2);
    sum += e2;
    ++count;
  }
  return count == 0 ? 0.0 : std::sqrt(sum / static_cast<double>(count));
}

}  // namespace quadtune
