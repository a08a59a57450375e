#include "quadtune/io/flight_files.hpp"

#include <condition_variable>
#include <deque>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <thread>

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

// Which columns a trace has (docs/formats.md §10.4): the mode's and the controller's.
struct TraceLayout {
  bool position, adaptive_c, adaptive_w, switching_gain;
  TraceLayout(FlightMode mode, ControllerType type)
      : position(mode == FlightMode::position),
        adaptive_c(type == ControllerType::nntsmc),
        adaptive_w(type == ControllerType::nntsmc || type == ControllerType::annc),
        switching_gain(type != ControllerType::pid && type != ControllerType::se3) {}

  std::vector<std::string> columns() const {
    const auto inner = inner_channel_names();
    std::vector<std::string> columns = {"time_s"};
    for (const auto& c : state_trace_columns()) columns.push_back(c);
    for (const auto& c : inner) {
      columns.push_back("ref_" + c);
      columns.push_back("err_" + c);
    }
    if (position) {
      for (const char* c : {"ref_x", "ref_y", "err_x", "err_y"}) columns.push_back(c);
    }
    for (const char* c : {"u_z_N", "u_roll_Nm", "u_pitch_Nm", "u_yaw_Nm"}) columns.push_back(c);
    for (int i = 1; i <= 4; ++i) columns.push_back("cmd" + std::to_string(i) + "_radps");
    columns.push_back("saturated");
    for (const auto& c : inner) {
      if (adaptive_c) columns.push_back("c_hat_" + c);
      if (adaptive_w) columns.push_back("w_norm_" + c);
      if (switching_gain) columns.push_back("L_hat_" + c);
      columns.push_back("s_" + c);
    }
    return columns;
  }

  // One tick's row, what FlightRecord::record keeps of it, at `out` (columns().size() values);
  // returns the end.
  double* row(double t, const PlantState<double>& x, const Eigen::Vector4d& reference, const Eigen::Vector4d& inner_reference,
              const Eigen::Vector2d& horizontal_error, const Eigen::Vector4d& virtual_input,
              const Eigen::Vector4d& rotor_command, int saturated_rotors,
              const std::array<ChannelTelemetry<double>, 4>& channel, double* out) const {
    *out++ = t;
    out = write_state_columns(x, out);
    for (std::size_t c = 0; c < 4; ++c) {
      *out++ = inner_reference(static_cast<int>(c));
      *out++ = channel[c].error;
    }
    if (position) {
      *out++ = reference(0);
      *out++ = reference(1);
      *out++ = horizontal_error(0);
      *out++ = horizontal_error(1);
    }
    for (int i = 0; i < 4; ++i) *out++ = virtual_input(i);
    for (int i = 0; i < 4; ++i) *out++ = rotor_command(i);
    *out++ = saturated_rotors > 0 ? 1.0 : 0.0;
    for (std::size_t c = 0; c < 4; ++c) {
      const ChannelTelemetry<double>& tm = channel[c];
      if (adaptive_c) *out++ = tm.c_hat;
      if (adaptive_w) *out++ = tm.w_norm;
      if (switching_gain) *out++ = tm.L_hat;
      *out++ = tm.sliding;
    }
    return out;
  }
};

// Every row of the record's trace, header first, into w.
void write_flight_trace(const FlightRecord& r, ControllerType type, CsvWriter& w) {
  const TraceLayout layout(r.mode, type);
  const std::vector<std::string> columns = layout.columns();
  w.header(columns);
  std::vector<double> row(columns.size());
  for (std::size_t k = 0; k < r.size(); ++k) {
    const double* end = layout.row(r.time_s[k], r.state[k], r.reference[k], r.inner_reference[k], r.horizontal_error[k],
                                   r.virtual_input[k], r.rotor_command[k], r.saturated_rotors[k], r.channel[k], row.data());
    if (end != row.data() + row.size()) throw std::logic_error("write_flight_trace: a row of the wrong width");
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

namespace quadtune {

// The flight fills blocks of rows (each tick's row written in place); a second thread turns each
// full block into text and writes it, while the flight flies on. The text is CsvWriter's, row
// after row as handed over: the same bytes as one thread's. At most kBlocksInFlight blocks wait,
// so memory stays bounded.
struct FlightTraceStream::Impl {
  static constexpr std::size_t kBlockRows = 128;
  static constexpr std::size_t kBlocksInFlight = 4;

  TraceLayout layout;
  CsvWriter writer;
  std::size_t width;
  std::vector<double> filling;  // the rows of the block being filled, width apart

  std::mutex mutex;
  std::condition_variable changed;
  std::deque<std::vector<double>> full;  // handed over, not yet written
  std::vector<std::vector<double>> spare;
  bool finished = false;  // no more blocks (commit, or destruction)
  bool abandoned = false;  // destroyed uncommitted: write nothing more
  std::exception_ptr error;  // the writing thread's failure, rethrown to the flight
  std::thread formatter;

  Impl(const std::string& path, FlightMode mode, ControllerType type, NumberFormat format)
      : layout(mode, type), writer(path, format), width(layout.columns().size()) {
    writer.header(layout.columns());
    filling.reserve(width * kBlockRows);
    formatter = std::thread([this] { format_blocks(); });
  }
  ~Impl() {
    if (!formatter.joinable()) return;  // committed
    {
      const std::lock_guard lock(mutex);
      finished = true;
      abandoned = true;
    }
    changed.notify_all();
    formatter.join();  // then ~CsvWriter removes the temporary
  }

  void format_blocks() {
    std::unique_lock lock(mutex);
    for (;;) {
      changed.wait(lock, [&] { return !full.empty() || finished; });
      if (full.empty() || abandoned || error) return;
      std::vector<double> block = std::move(full.front());
      full.pop_front();
      lock.unlock();
      try {
        for (std::size_t at = 0; at < block.size(); at += width) writer.row(block.data() + at, width);
      } catch (...) {
        lock.lock();
        error = std::current_exception();
        changed.notify_all();
        return;
      }
      block.clear();
      lock.lock();
      spare.push_back(std::move(block));
      changed.notify_all();
    }
  }

  // Hands the filled block over and takes an empty one; rethrows a failure of the writing thread.
  void hand_over() {
    std::unique_lock lock(mutex);
    changed.wait(lock, [&] { return full.size() < kBlocksInFlight || error; });
    if (error) std::rethrow_exception(error);
    full.push_back(std::move(filling));
    if (spare.empty()) {
      filling = std::vector<double>();
      filling.reserve(width * kBlockRows);
    } else {
      filling = std::move(spare.back());
      spare.pop_back();
    }
    lock.unlock();
    changed.notify_all();
  }

  // Room for the next row at the end of the block being filled; `finish_row` keeps it.
  double* next_row() {
    filling.resize(filling.size() + width);
    return filling.data() + filling.size() - width;
  }
  void finish_row() {
    if (filling.size() == width * kBlockRows) hand_over();
  }

  void commit() {
    if (!filling.empty()) hand_over();
    {
      const std::lock_guard lock(mutex);
      finished = true;
    }
    changed.notify_all();
    formatter.join();
    if (error) std::rethrow_exception(error);
    writer.commit();
  }
};

FlightTraceStream::FlightTraceStream(const std::string& path, FlightMode mode, ControllerType type, NumberFormat format)
    : impl_(std::make_unique<Impl>(path, mode, type, format)) {}

FlightTraceStream::~FlightTraceStream() = default;

void FlightTraceStream::write(const Tick<double>& tick) {
  const ControllerTelemetry<double>& tm = tick.telemetry;
  double* const row = impl_->next_row();
  const double* end = impl_->layout.row(tick.t, tick.state, tick.reference.value, tm.inner_reference, tm.horizontal_error,
                                        tm.virtual_input_applied, tm.rotor_speed_cmd_radps, tm.saturated_rotors, tm.channel,
                                        row);
  if (end != row + impl_->width) throw std::logic_error("FlightTraceStream: a row of the wrong width");
  impl_->finish_row();
}

void FlightTraceStream::commit() { impl_->commit(); }

}  // namespace quadtune
