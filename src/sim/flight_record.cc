#include "quadtune/sim/flight_record.hpp"

#include <cmath>

#include "quadtune/io/csv.hpp"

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
  channel.push_back(tick.telemetry.channel);
}

namespace {

// Errors and values of one reported channel over the flight.
struct Series {
  std::vector<double> error, value, reference;
};

ChannelMetrics channel_metrics(const Series& s, const std::vector<double>& t, double dt) {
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

nlohmann::ordered_json channel_json(const ChannelMetrics& m) {
  nlohmann::ordered_json j = {{"rms_error", m.rms_error}, {"max_abs_error", m.max_abs_error}, {"iae", m.iae}, {"itae", m.itae}};
  j["settling_time_s"] = m.settling_time_s ? nlohmann::ordered_json(*m.settling_time_s) : nlohmann::ordered_json();
  j["overshoot_percent"] = m.overshoot_percent ? nlohmann::ordered_json(*m.overshoot_percent) : nlohmann::ordered_json();
  return j;
}

}  // namespace

FlightMetrics compute_metrics(const FlightRecord& r, double hover_thrust_N) {
  FlightMetrics m;
  const std::size_t n = r.size();
  m.crashed = r.outcome.crashed;
  m.crash_time_s = r.outcome.crash_time_s;
  m.crash_reason = r.outcome.crash_reason;
  if (n == 0) return m;
  const double dt = n > 1 ? r.time_s[1] - r.time_s[0] : 0.0;
  m.duration_s = r.time_s.back() - r.time_s.front() + dt;

  std::vector<Series> series;
  m.channel_names = {"z", "roll", "pitch", "yaw"};
  for (int c = 0; c < 4; ++c) {
    Series s;
    for (std::size_t k = 0; k < n; ++k) {
      s.error.push_back(r.channel[k][static_cast<std::size_t>(c)].error);
      s.reference.push_back(r.inner_reference[k](c));
      s.value.push_back(r.inner_reference[k](c) + r.channel[k][static_cast<std::size_t>(c)].error);
    }
    series.push_back(std::move(s));
  }
  if (r.mode == FlightMode::position) {
    for (int c = 0; c < 2; ++c) {
      m.channel_names.push_back(c == 0 ? "x" : "y");
      Series s;
      for (std::size_t k = 0; k < n; ++k) {
        s.error.push_back(r.horizontal_error[k](c));
        s.reference.push_back(r.reference[k](c));
        s.value.push_back(r.state[k](c));
      }
      series.push_back(std::move(s));
    }
  }
  for (const Series& s : series) m.channel.push_back(channel_metrics(s, r.time_s, dt));

  double pos2 = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    double e2;
    if (r.mode == FlightMode::position) {
      e2 = (r.state[k].head<3>() - r.reference[k].head<3>()).squaredNorm();
    } else {
      const double e = r.state[k](2) - r.reference[k](0);
      e2 = e * e;
    }
    pos2 += e2;
    m.position_max_error_m = std::max(m.position_max_error_m, std::sqrt(e2));
  }
  m.position_rms_error_m = std::sqrt(pos2 / static_cast<double>(n));

  const Eigen::Vector4d hover(hover_thrust_N, 0.0, 0.0, 0.0);
  Eigen::Vector4d effort2 = Eigen::Vector4d::Zero();
  double tv = 0.0, msi = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    effort2 += (r.virtual_input[k] - hover).cwiseAbs2();
    if (r.saturated_rotors[k] > 0) m.saturation_time_s += dt;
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

nlohmann::ordered_json metrics_to_json(const FlightMetrics& m) {
  nlohmann::ordered_json j;
  j["duration_s"] = m.duration_s;
  j["crashed"] = m.crashed;
  j["crash_time_s"] = m.crashed ? nlohmann::ordered_json(m.crash_time_s) : nlohmann::ordered_json();
  j["crash_reason"] = m.crash_reason;
  nlohmann::ordered_json channels;
  for (std::size_t i = 0; i < m.channel.size(); ++i) channels[m.channel_names[i]] = channel_json(m.channel[i]);
  j["channels"] = channels;
  j["position_rms_error_m"] = m.position_rms_error_m;
  j["position_max_error_m"] = m.position_max_error_m;
  j["control_effort_rms"] = {{"u_z_N", m.control_effort_rms(0)},
                             {"u_roll_Nm", m.control_effort_rms(1)},
                             {"u_pitch_Nm", m.control_effort_rms(2)},
                             {"u_yaw_Nm", m.control_effort_rms(3)}};
  j["chattering"] = {{"total_variation_radps_per_s", m.chattering_total_variation},
                     {"mean_squared_increment_radps2", m.chattering_mean_squared_increment}};
  j["saturation_time_s"] = m.saturation_time_s;
  return j;
}

std::string flight_trace_csv(const FlightRecord& r, ControllerType type) {
  const auto inner = inner_channel_names();
  std::vector<std::string> columns = {"time_s"};
  for (const auto& c : state_trace_columns()) columns.push_back(c);
  for (const auto& c : inner) {
    columns.push_back("ref_" + c);
    columns.push_back("err_" + c);
  }
  const bool position = r.mode == FlightMode::position;
  if (position) {
    for (const char* c : {"ref_x", "ref_y", "err_x", "err_y"}) columns.push_back(c);
  }
  for (const char* c : {"u_z_N", "u_roll_Nm", "u_pitch_Nm", "u_yaw_Nm"}) columns.push_back(c);
  for (int i = 1; i <= 4; ++i) columns.push_back("cmd" + std::to_string(i) + "_radps");
  columns.push_back("saturated");
  const bool adaptive_c = type == ControllerType::nntsmc;
  const bool adaptive_w = type == ControllerType::nntsmc || type == ControllerType::annc;
  const bool switching_gain = type != ControllerType::pid;
  for (const auto& c : inner) {
    if (adaptive_c) columns.push_back("c_hat_" + c);
    if (adaptive_w) columns.push_back("w_norm_" + c);
    if (switching_gain) columns.push_back("L_hat_" + c);
    columns.push_back("s_" + c);
  }
  std::string out = csv_header(columns);
  std::vector<double> row;
  for (std::size_t k = 0; k < r.size(); ++k) {
    row.clear();
    row.push_back(r.time_s[k]);
    append_state_columns(r.state[k], row);
    for (std::size_t c = 0; c < 4; ++c) {
      row.push_back(r.inner_reference[k](static_cast<int>(c)));
      row.push_back(r.channel[k][c].error);
    }
    if (position) {
      row.push_back(r.reference[k](0));
      row.push_back(r.reference[k](1));
      row.push_back(r.horizontal_error[k](0));
      row.push_back(r.horizontal_error[k](1));
    }
    for (int i = 0; i < 4; ++i) row.push_back(r.virtual_input[k](i));
    for (int i = 0; i < 4; ++i) row.push_back(r.rotor_command[k](i));
    row.push_back(r.saturated_rotors[k] > 0 ? 1.0 : 0.0);
    for (std::size_t c = 0; c < 4; ++c) {
      const ChannelTelemetry<double>& t = r.channel[k][c];
      if (adaptive_c) row.push_back(t.c_hat);
      if (adaptive_w) row.push_back(t.w_norm);
      if (switching_gain) row.push_back(t.L_hat);
      row.push_back(t.sliding);
    }
    out += csv_line(row);
  }
  return out;
}

}  // namespace quadtune
