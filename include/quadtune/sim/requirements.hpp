#pragma once
// What a validation decides: statistics of the per-scenario flight metrics over a set of
// scenarios, and requirements on them (docs/formats.md §6). Percentiles are nearest-rank: the
// p-th percentile of N values is the value of rank ceil(p N / 100) (at least 1) in ascending
// order, ties ranked by scenario index, so every statistic is the metric of one named scenario.
#include <optional>
#include <string>
#include <vector>

#include "quadtune/runtime/flight_mode.hpp"
#include "quadtune/sim/flight_record.hpp"

namespace quadtune {

// The per-scenario metrics that requirements and aggregates name (docs/formats.md §12):
//   rms_error.<ch>, max_abs_error.<ch>     ch: z, roll, pitch, yaw (+ x, y in position mode)
//   position_rms_error_m, position_max_error_m, saturation_time_s, tilt_floor_time_s,
//   control_effort_rms.<u>                 u: u_z_N, u_roll_Nm, u_pitch_Nm, u_yaw_Nm
//   chattering_total_variation, chattering_mean_squared_increment
std::vector<std::string> scenario_metric_names(FlightMode mode);
// The named metric of one flight; std::invalid_argument for a name not in scenario_metric_names.
double scenario_metric(const FlightMetrics& metrics, const std::string& name);

inline const std::string kCrashedScenarios = "crashed_scenarios";
// Evidence (docs/formats.md §6): "a scenario of this world fails with probability at most max, at
// confidence": the one-sided Clopper-Pearson bound over the scenarios flown, a scenario failing when
// it crashes or breaks a metric's bound on its own flight (io/validation_files.hpp judges it).
inline const std::string kFailureProbability = "failure_probability";

// "the p-th percentile of metric over the scenarios is at most max", for kCrashedScenarios
// "at most max scenarios crash", for kFailureProbability the bound above. A crashed scenario ranks above every flown one (its metrics cover
// only the flight until the crash), so a percentile that reaches a crash fails.
struct Requirement {
  std::string metric;
  double percentile = 100.0;  // (0, 100]; not used by kCrashedScenarios
  double max = 0.0;           // >= 0, in the metric's unit
  double confidence = 0.95;   // kFailureProbability only: in (0, 1)
  std::string describe() const;  // e.g. "p95 of rms_error.z <= 0.05"
  bool is_evidence() const { return metric == kFailureProbability; }
};

// The requirements on metrics and crashes alone (what one flight, or a few, can be judged by).
std::vector<Requirement> without_evidence(const std::vector<Requirement>& requirements);

// 1-based nearest rank of the p-th percentile of n >= 1 values.
int nearest_rank(double percentile, int n);

struct RequirementResult {
  Requirement requirement;
  bool holds = false;
  std::optional<double> value;  // empty when the scenario at the rank crashed
  int scenario = -1;            // the index giving the value (crashed count: the first crash, -1 if none)
  // max - value (the metric's unit), and that over max (when max > 0): negative when it fails.
  std::optional<double> margin;
  std::optional<double> relative_margin;
};

// One flight's outcome as the statistics see it.
struct ScenarioMetrics {
  int index = 0;
  const FlightMetrics* metrics = nullptr;
};

// A requirement on a metric or on crashes (std::invalid_argument for kFailureProbability).
RequirementResult evaluate(const Requirement& requirement, const std::vector<ScenarioMetrics>& scenarios);

// Aggregates of one metric over the scenarios that did not crash (count may be 0: then the
// statistics are NaN and the scenario indices -1).
struct MetricSummary {
  std::string metric;
  int count = 0;
  double mean = 0.0, p50 = 0.0, p95 = 0.0, p99 = 0.0, worst = 0.0;
  int p50_scenario = -1, p95_scenario = -1, p99_scenario = -1, worst_scenario = -1;
};

std::vector<MetricSummary> summarise(const std::vector<ScenarioMetrics>& scenarios, FlightMode mode);

// The smallest relative margin over the requirements on metrics (not kCrashedScenarios or
// kFailureProbability) for one flight, as if
// it were the whole set: max - value over max (minus the value when max is 0); +inf when no
// requirement bounds a metric, -inf for a crashed flight.
double tightest_margin(const std::vector<Requirement>& requirements, const FlightMetrics& metrics);

// How close one flight comes to breaking the requirements, for ranking scenarios (the worst
// scenario of a validation) and for the worst-case search, which minimises it. With m the tightest
// margin (or minus the position RMS error when no requirement bounds a metric):
//   m                        for m >= 0
//   m / (1 - m) in (-1, 0)   for m < 0   (monotone, continuous with slope 1 at 0, and far from flat:
//                            margins -30 and -50 score -0.968 and -0.980, where exp(m) - 1 would
//                            give -1 for both in double precision)
//   -2 + t_crash / T         for a crash, in [-2, -1]: below every flight that did not crash, an
//                            earlier crash lower still (T the planned duration of the flight)
double severity_score(const std::vector<Requirement>& requirements, const FlightMetrics& metrics,
                      double planned_duration_s);

}  // namespace quadtune
