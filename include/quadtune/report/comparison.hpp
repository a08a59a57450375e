#pragma once
// What `quadtune compare` writes (docs/comparison.md §4, docs/formats.md §7.1): every controller
// tuned on the same problem with the same pipeline and budget, then validated on the same
// scenarios; comparison.json, comparison.md (the table, the paper's Table 1 beside it) and
// comparison.csv, each metric in two readings (the whole flight and t >= the problem's window),
// and two figures (gnuplot, like report/figures.hpp): the controllers' error distributions side
// by side and one flight of each overlaid.
#include <array>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "quadtune/io/validation_files.hpp"
#include "quadtune/tune/tuning_record.hpp"

namespace quadtune {

// The metrics of one reading (whole flight or window) of one controller over the flown scenarios.
struct ComparisonReading {
  // Tracking error: per scenario the RMS over the mode's four reference channels of each channel's
  // RMS error (z, roll, pitch, yaw in attitude mode; x, y, z, yaw in position mode), m and rad mixed
  // as the paper's attitude setting mixes them; then the mean, p95 and worst over the scenarios.
  double tracking_mean = 0.0, tracking_p95 = 0.0, tracking_worst = 0.0;
  double position_rms_mean = 0.0;     // position_rms_error_m (altitude in attitude mode), mean
  double effort_z_N = 0.0;            // mean of RMS(u_z - u_ff,z): the controller's own thrust effort
  double effort_torque_Nm = 0.0;      // mean of RMS over roll, pitch, yaw of RMS(u - u_ff)
  double effort_z_total_N = 0.0;      // mean of control_effort_rms u_z (u_z - m g, feedforward included)
  double chattering = 0.0;            // mean of chattering_mean_squared_increment, (rad/s)^2
  double saturation_time_s = 0.0;     // mean
  int flown = 0;                      // scenarios that did not crash
};

struct ControllerComparison {
  std::string controller;
  std::string start_gain_set;   // the file tuning started from
  std::string tuned_gain_set;   // relative to the output directory
  int gains_searched = 0;
  long budget_nlopt_evaluations = 0;  // the NLopt stages' max_evaluations (times multistart), summed
  long budget_ceres_iterations = 0;   // the Ceres stages' max_iterations, summed
  long evaluations = 0;               // evaluations used, the starting point's included
  std::vector<long> stage_evaluations;  // per stage (a Ceres iteration may evaluate more than once)
  double cost_start = 0.0, cost_best = 0.0;
  std::vector<GainAtBound> at_bounds;
  double tune_wall_s = 0.0, validate_wall_s = 0.0;
  std::vector<ScenarioOutcome> outcomes;  // whole-flight metrics, as quadtune validate computes them
  ValidationVerdict verdict;
  std::vector<double> tracking_whole, tracking_window;  // per scenario (NaN when crashed)
  ComparisonReading whole, window;
  double pass_rate = 0.0;  // scenarios whose every requirement holds on that flight alone (none crashed)
  int crashed = 0;
};

// The per-scenario tracking error of ComparisonReading: sqrt(1/4 sum_c rms_c^2) over the mode's channels.
double combined_tracking_error(const FlightMetrics& metrics, FlightMode mode);

// Fills a reading from per-scenario metrics and the effort above feedforward of each flight.
ComparisonReading reading_of(const std::vector<FlightMetrics>& metrics, const std::vector<Eigen::Vector4d>& effort_ff,
                             FlightMode mode, std::vector<double>* tracking);

struct ComparisonRun {
  std::string problem_file, problem_sha256, problem_name;
  nlohmann::ordered_json scenarios;  // what was flown (validate's "scenarios" inputs object), and count
  int count = 0;
  double window_start_s = 0.0;
  FlightMode mode = FlightMode::attitude;
  std::string normalisers;  // "shared" or "own"
  nlohmann::ordered_json stages;  // the pipeline every controller ran
  std::vector<Requirement> requirements;
  std::vector<ControllerComparison> controllers;
  std::string tool;
};

std::string comparison_json(const ComparisonRun& run);
std::string comparison_markdown(const ComparisonRun& run);
std::string comparison_csv(const ComparisonRun& run);

// One flight's tracking errors of the mode's reference channels: rows of t, e_1..e_4.
using ErrorTrace = std::vector<std::array<double, 5>>;
ErrorTrace error_trace(const FlightRecord& record, int every_ticks);

// error_distributions.png: the empirical CDF of each controller's tracking error over the scenarios,
// whole flight and window side by side. flights.png: one flight of each controller (traces in the
// order of run.controllers) overlaid, one panel per reference channel.
void write_comparison_figures(const ComparisonRun& run, const std::vector<ErrorTrace>& traces,
                              const std::string& out_dir, const std::string& title);

}  // namespace quadtune
