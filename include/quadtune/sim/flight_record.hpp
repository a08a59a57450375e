#pragma once
// What a closed-loop flight leaves behind: the per-tick record (io/flight_files.hpp writes it),
// and the metrics computed from it (each defined in docs/formats.md §12).
#include <array>
#include <deque>
#include <optional>
#include <string>
#include <vector>

#include "quadtune/sim/closed_loop.hpp"

namespace quadtune {

struct FlightRecord {
  FlightMode mode = FlightMode::attitude;
  std::vector<double> time_s;
  std::vector<PlantState<double>> state;
  std::vector<Eigen::Vector4d> reference;        // the mode's channels (flight_mode.hpp)
  std::vector<Eigen::Vector4d> inner_reference;  // z_d, phi_d, theta_d, psi_d as the inner loop saw them
  std::vector<Eigen::Vector2d> horizontal_error;
  std::vector<Eigen::Vector4d> virtual_input;    // applied, after the mixer
  std::vector<Eigen::Vector4d> rotor_command;
  std::vector<int> saturated_rotors;
  std::vector<char> tilt_floor_active;
  std::vector<std::array<ChannelTelemetry<double>, 4>> channel;
  FlightOutcome outcome;

  void record(const Tick<double>& tick);
  std::size_t size() const { return time_s.size(); }
};

struct ChannelMetrics {
  double rms_error = 0.0;
  double max_abs_error = 0.0;
  double iae = 0.0;   // integral of |e| dt
  double itae = 0.0;  // integral of t |e| dt
  std::optional<double> settling_time_s;  // step references only: last exit from the 2 % band
  std::optional<double> overshoot_percent;
};

struct FlightMetrics {
  std::vector<std::string> channel_names;  // z, roll, pitch, yaw (+ x, y in position mode)
  std::vector<ChannelMetrics> channel;
  double position_rms_error_m = 0.0;   // 3D in position mode, altitude in attitude mode
  double position_max_error_m = 0.0;
  Eigen::Vector4d control_effort_rms = Eigen::Vector4d::Zero();  // RMS of u - u_hover, per inner channel
  double chattering_total_variation = 0.0;       // sum_i sum_k |cmd_i(k+1) - cmd_i(k)| / duration [rad/s per s]
  double chattering_mean_squared_increment = 0.0;  // mean over k, i of (cmd_i(k+1) - cmd_i(k))^2 [(rad/s)^2]
  double saturation_time_s = 0.0;
  double tilt_floor_time_s = 0.0;  // time the mixer's tilt compensation sat on tilt_cos_floor
  double duration_s = 0.0;
  bool crashed = false;
  double crash_time_s = 0.0;
  std::string crash_reason;
};

// What compute_metrics needs of a flight, gathered tick by tick and kept by the commands that need
// only the metrics (validate, simulate; the record costs most of a flight's time). A metric that is
// a sum over the ticks is summed as the ticks come, in their order: the same additions as over the
// whole series, so the same bits. Only what the flight's end decides is kept whole: each channel's
// values (a step's overshoot and settling time are measured from its final reference) and the
// times; of the references, the first and the last tenth of the ticks (where the step must rest).
// Memory touched for the first time costs about 10 us a page on this project's VM; this saves a
// `simulate` of the default problem about 270 such pages, and keeping only the references' last
// tenth 75 more (docs/performance.md §3).
class MetricSeries {
 public:
  MetricSeries(FlightMode mode, long ticks, double hover_thrust_N);  // room for `ticks` + 1 ticks
  void record(const Tick<double>& tick);
  // One tick: per reported channel (z, roll, pitch, yaw (+ x, y)) its error, value and reference.
  void add(double t, const double* error, const double* value, const double* reference, double position_error_squared,
           const Eigen::Vector4d& virtual_input, const Eigen::Vector4d& rotor_command, bool saturated,
           bool tilt_floor_active);

  FlightOutcome outcome;

 private:
  struct ChannelSums {
    double sum2 = 0.0, max_abs_error = 0.0, iae = 0.0, itae = 0.0;
    std::vector<double> value;
    double first_reference = 0.0;
    std::deque<double> reference_tail;  // the references of the last n / 10 + 1 of the n ticks so far
  };
  // The sums that do not need dt, and those that do (iae, itae, the saturated and tilt-floor
  // times): the first tick's wait for the second, which gives dt; they are the first additions to
  // their sums, so the order stays the ticks'.
  void sum_without_dt(const double* abs_error, double position_error_squared, const Eigen::Vector4d& virtual_input,
                      const Eigen::Vector4d& rotor_command);
  void sum_with_dt(double t, const double* abs_error, bool saturated, bool tilt_floor_active);
  friend FlightMetrics compute_metrics(const MetricSeries& series);

  FlightMode mode_;
  double hover_thrust_N_;
  std::vector<double> time_s_;
  std::vector<ChannelSums> channels_;
  double dt_ = 0.0;  // the second tick's time less the first's
  double first_t_ = 0.0, first_abs_error_[6] = {};  // the first tick's, until dt is known
  bool first_saturated_ = false, first_tilt_floor_active_ = false;
  double position_sum_ = 0.0, position_max_ = 0.0;
  Eigen::Vector4d effort2_ = Eigen::Vector4d::Zero();
  Eigen::Vector4d last_command_ = Eigen::Vector4d::Zero();
  double total_variation_ = 0.0, squared_increments_ = 0.0;
  double saturation_time_s_ = 0.0, tilt_floor_time_s_ = 0.0;
};

// The metrics of the flight the series gathered (hover_thrust_N, given to the series: the nominal
// m g, the reference of the z channel's control effort).
FlightMetrics compute_metrics(const MetricSeries& series);
// The same metrics, from the record's series (bit for bit those of a MetricSeries of the flight).
FlightMetrics compute_metrics(const FlightRecord& record, double hover_thrust_N);

// The metrics over the ticks at t >= from_s only, every metric as compute_metrics defines it over
// that window (quadtune compare reports both readings, docs/comparison.md §4): from_s at or
// before the first tick gives compute_metrics(record) bit for bit.
FlightMetrics compute_metrics_from(const FlightRecord& record, double hover_thrust_N, double from_s);

// The controller's own effort: the RMS over the ticks at t >= from_s of u_applied - u_ff per inner
// channel, u_ff = c_nom (r_ddot - f_nom) the reference's feedforward on the nominal model
// (c_nom = m, I_xx, I_yy, I_zz; f_nom = -g in z, 0 for the angles), r_ddot the central second
// difference of the inner reference (one-sided at the ends). docs/comparison.md §4.
Eigen::Vector4d effort_above_feedforward_rms(const FlightRecord& record, const Eigen::Vector4d& nominal_c,
                                             double gravity_mps2, double from_s);

// The RMS of the 3-D position error |p - p_d| over the ticks at t >= from_s (position mode; the
// altitude error in attitude mode), e.g. from_s = 2 to leave out the start-up transient. 0 when no
// tick is that late.
double position_rms_error_after(const FlightRecord& record, double from_s);

}  // namespace quadtune
