#include "quadtune/io/flight_files.hpp"

#include "quadtune/io/csv.hpp"

namespace quadtune {

namespace {

nlohmann::ordered_json channel_json(const ChannelMetrics& m) {
  nlohmann::ordered_json j = {{"rms_error", m.rms_error}, {"max_abs_error", m.max_abs_error}, {"iae", m.iae}, {"itae", m.itae}};
  j["settling_time_s"] = m.settling_time_s ? nlohmann::ordered_json(*m.settling_time_s) : nlohmann::ordered_json();
  j["overshoot_percent"] = m.overshoot_percent ? nlohmann::ordered_json(*m.overshoot_percent) : nlohmann::ordered_json();
  return j;
}

}  // namespace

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
  j["tilt_floor_time_s"] = m.tilt_floor_time_s;
  return j;
}

namespace {

// Every row of the record's trace, header first, into w (README.md "Closed-loop trace CSV").
void write_flight_trace(const FlightRecord& r, ControllerType type, CsvWriter& w) {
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
  const bool switching_gain = type != ControllerType::pid && type != ControllerType::se3;
  for (const auto& c : inner) {
    if (adaptive_c) columns.push_back("c_hat_" + c);
    if (adaptive_w) columns.push_back("w_norm_" + c);
    if (switching_gain) columns.push_back("L_hat_" + c);
    columns.push_back("s_" + c);
  }
  w.header(columns);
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
    w.row(row);
  }
}

}  // namespace

std::string flight_trace_csv(const FlightRecord& r, ControllerType type) {
  CsvWriter w;
  write_flight_trace(r, type, w);
  return w.text();
}

void write_flight_trace_csv(const std::string& path, const FlightRecord& r, ControllerType type, NumberFormat format) {
  CsvWriter w(path, format);
  write_flight_trace(r, type, w);
  w.commit();
}

}  // namespace quadtune
