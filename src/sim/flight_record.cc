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

// The tick's error, value and reference of channel c (z, roll, pitch, yaw, x, y).
void append_channel(ChannelSeries& s, double error, double value, double reference) {
  s.error.push_back(error);
  s.value.push_back(value);
  s.reference.push_back(reference);
}

ChannelMetrics channel_metrics(const ChannelSeries& s, const std::vector<double>& t, double dt) {
  ChannelMetrics m;
  const std::size_t n = s.error.size();
  if (n == 0) return m;
  double sum2 = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const double e = std::abs(s.error[k]);
    sum2 += e * e;
    m.max_abs_error = std::max(m.max_abs_error, e);
    m.iae += e * dt;
    m.itae += t[k] * e * dt;
  }
  m.rms_error = std::sqrt(sum2 / static_cast<double>(n));
  // Step metrics when the reference moves and then rests for the last tenth of the flight.
  const double step = s.reference.back() - s.reference.front();
  bool rests = true;
  for (std::size_t k = n - n / 10 - 1; k < n; ++k)
    if (std::abs(s.reference[k] - s.reference.back()) > 1e-9 * std::max(1.0, std::abs(step))) rests = false;
  if (std::abs(step) > 1e-6 && rests) {
    const double final_ref = s.reference.back(), band = 0.02 * std::abs(step);
    double overshoot = 0.0, settle = t.front();
    for (std::size_t k = 0; k < n; ++k) {
      overshoot = std::max(overshoot, (step > 0 ? 1.0 : -1.0) * (s.value[k] - final_ref));
      if (std::abs(s.value[k] - final_ref) > band) settle = k + 1 < n ? t[k + 1] : t[k];
    }
    m.overshoot_percent = 100.0 * overshoot / std::abs(step);
    m.settling_time_s = settle;
  }
  return m;
}

}  // namespace

MetricSeries::MetricSeries(FlightMode m, long ticks) : mode(m), channels(m == FlightMode::position ? 6 : 4) {
  const auto n = static_cast<std::size_t>(std::max(0L, ticks) + 1);
  time_s.reserve(n);
  for (ChannelSeries& c : channels) {
    c.error.reserve(n);
    c.value.reserve(n);
    c.reference.reserve(n);
  }
  position_error_squared.reserve(n);
  virtual_input.reserve(n);
  rotor_command.reserve(n);
  saturated.reserve(n);
  tilt_floor_active.reserve(n);
}

void MetricSeries::record(const Tick<double>& tick) {
  const ControllerTelemetry<double>& tm = tick.telemetry;
  time_s.push_back(tick.t);
  for (int c = 0; c < 4; ++c) {
    const double e = tm.channel[static_cast<std::size_t>(c)].error;
    append_channel(channels[static_cast<std::size_t>(c)], e, tm.inner_reference(c) + e, tm.inner_reference(c));
  }
  const Eigen::Vector4d& ref = tick.reference.value;
  if (mode == FlightMode::position) {
    for (int c = 0; c < 2; ++c)
      append_channel(channels[static_cast<std::size_t>(4 + c)], tm.horizontal_error(c), tick.state(c), ref(c));
    position_error_squared.push_back((tick.state.head<3>() - ref.head<3>()).squaredNorm());
  } else {
    const double e = tick.state(2) - ref(0);
    position_error_squared.push_back(e * e);
  }
  virtual_input.push_back(tm.virtual_input_applied);
  rotor_command.push_back(tm.rotor_speed_cmd_radps);
  saturated.push_back(tm.saturated_rotors > 0 ? 1 : 0);
  tilt_floor_active.push_back(tm.tilt_floor_active ? 1 : 0);
}

FlightMetrics compute_metrics(const FlightRecord& r, double hover_thrust_N) {
  return compute_metrics_from(r, hover_thrust_N, -std::numeric_limits<double>::infinity());
}

FlightMetrics compute_metrics_from(const FlightRecord& r, double hover_thrust_N, double from_s) {
  MetricSeries s(r.mode, static_cast<long>(r.size()));
  s.outcome = r.outcome;
  for (std::size_t k = 0; k < r.size(); ++k) {
    if (r.time_s[k] < from_s) continue;
    s.time_s.push_back(r.time_s[k]);
    for (std::size_t c = 0; c < 4; ++c) {
      const double e = r.channel[k][c].error;
      append_channel(s.channels[c], e, r.inner_reference[k](static_cast<int>(c)) + e,
                     r.inner_reference[k](static_cast<int>(c)));
    }
    if (r.mode == FlightMode::position) {
      for (int c = 0; c < 2; ++c)
        append_channel(s.channels[static_cast<std::size_t>(4 + c)], r.horizontal_error[k](c), r.state[k](c),
                       r.reference[k](c));
      s.position_error_squared.push_back((r.state[k].head<3>() - r.reference[k].head<3>()).squaredNorm());
    } else {
      const double e = r.state[k](2) - r.reference[k](0);
      s.position_error_squared.push_back(e * e);
    }
    s.virtual_input.push_back(r.virtual_input[k]);
    s.rotor_command.push_back(r.rotor_command[k]);
    s.saturated.push_back(r.saturated_rotors[k] > 0 ? 1 : 0);
    s.tilt_floor_active.push_back(r.tilt_floor_active[k]);
  }
  return compute_metrics(s, hover_thrust_N);
}

FlightMetrics compute_metrics(const MetricSeries& r, double hover_thrust_N) {
  FlightMetrics m;
  const std::size_t n = r.time_s.size();
  m.crashed = r.outcome.crashed;
  m.crash_time_s = r.outcome.crash_time_s;
  m.crash_reason = r.outcome.crash_reason;
  if (n == 0) return m;
  const double dt = n > 1 ? r.time_s[1] - r.time_s[0] : 0.0;
  m.duration_s = r.time_s.back() - r.time_s.front() + dt;

  m.channel_names = {"z", "roll", "pitch", "yaw"};
  if (r.mode == FlightMode::position) m.channel_names.insert(m.channel_names.end(), {"x", "y"});
  for (const ChannelSeries& s : r.channels) m.channel.push_back(channel_metrics(s, r.time_s, dt));

  double pos2 = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const double e2 = r.position_error_squared[k];
    pos2 += e2;
    m.position_max_error_m = std::max(m.position_max_error_m, std::sqrt(e2));
  }
  m.position_rms_error_m = std::sqrt(pos2 / static_cast<double>(n));

  const Eigen::Vector4d hover(hover_thrust_N, 0.0, 0.0, 0.0);
  Eigen::Vector4d effort2 = Eigen::Vector4d::Zero();
  double tv = 0.0, msi = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    effort2 += (r.virtual_input[k] - hover).cwiseAbs2();
    if (r.saturated[k]) m.saturation_time_s += dt;
    if (r.tilt_floor_active[k]) m.tilt_floor_time_s += dt;
    if (k + 1 < n) {
      const Eigen::Vector4d d = r.rotor_command[k + 1] - r.rotor_command[k];
      tv += d.cwiseAbs().sum();
      msi += d.squaredNorm();
    }
  }
  m.control_effort_rms = (effort2 / static_cast<double>(n)).cwiseSqrt();
  m.chattering_total_variation = tv / m.duration_s;
  m.chattering_mean_squared_increment = n > 1 ? msi / (4.0 * static_cast<double>(n - 1)) : 0.0;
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
