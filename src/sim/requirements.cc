#include "quadtune/sim/requirements.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace quadtune {

namespace {

const std::vector<std::string>& effort_names() {
  static const std::vector<std::string> names = {"u_z_N", "u_roll_Nm", "u_pitch_Nm", "u_yaw_Nm"};
  return names;
}

std::vector<std::string> channel_names(FlightMode mode) {
  std::vector<std::string> c = {"z", "roll", "pitch", "yaw"};
  if (mode == FlightMode::position) c.insert(c.end(), {"x", "y"});
  return c;
}

// "rms_error.z" -> ("rms_error", "z"); no dot -> (name, "").
std::pair<std::string, std::string> split_metric(const std::string& name) {
  const auto dot = name.find('.');
  if (dot == std::string::npos) return {name, ""};
  return {name.substr(0, dot), name.substr(dot + 1)};
}

const ChannelMetrics& channel_of(const FlightMetrics& m, const std::string& channel, const std::string& name) {
  for (std::size_t i = 0; i < m.channel_names.size(); ++i)
    if (m.channel_names[i] == channel) return m.channel[i];
  throw std::invalid_argument("no metric " + name + ": the flight has no channel " + channel);
}

// The scenarios sorted by the metric, ascending, ties by index; crashed ones last (by index).
std::vector<std::pair<double, int>> ranked(const std::vector<ScenarioMetrics>& scenarios, const std::string& metric,
                                           bool include_crashed) {
  std::vector<std::pair<double, int>> v;
  for (const ScenarioMetrics& s : scenarios) {
    if (s.metrics->crashed) {
      if (include_crashed) v.emplace_back(std::numeric_limits<double>::infinity(), s.index);
    } else {
      v.emplace_back(scenario_metric(*s.metrics, metric), s.index);
    }
  }
  std::sort(v.begin(), v.end());
  return v;
}

}  // namespace

std::vector<std::string> scenario_metric_names(FlightMode mode) {
  std::vector<std::string> names;
  for (const std::string& c : channel_names(mode)) names.push_back("rms_error." + c);
  for (const std::string& c : channel_names(mode)) names.push_back("max_abs_error." + c);
  for (const char* n : {"position_rms_error_m", "position_max_error_m", "saturation_time_s", "tilt_floor_time_s"})
    names.emplace_back(n);
  for (const std::string& u : effort_names()) names.push_back("control_effort_rms." + u);
  names.emplace_back("chattering_total_variation");
  names.emplace_back("chattering_mean_squared_increment");
  return names;
}

double scenario_metric(const FlightMetrics& m, const std::string& name) {
  const auto [group, item] = split_metric(name);
  if (group == "rms_error" && !item.empty()) return channel_of(m, item, name).rms_error;
  if (group == "max_abs_error" && !item.empty()) return channel_of(m, item, name).max_abs_error;
  if (group == "control_effort_rms") {
    const auto& e = effort_names();
    const auto it = std::find(e.begin(), e.end(), item);
    if (it != e.end()) return m.control_effort_rms(static_cast<int>(it - e.begin()));
  }
  if (item.empty()) {
    if (name == "position_rms_error_m") return m.position_rms_error_m;
    if (name == "position_max_error_m") return m.position_max_error_m;
    if (name == "saturation_time_s") return m.saturation_time_s;
    if (name == "tilt_floor_time_s") return m.tilt_floor_time_s;
    if (name == "chattering_total_variation") return m.chattering_total_variation;
    if (name == "chattering_mean_squared_increment") return m.chattering_mean_squared_increment;
  }
  throw std::invalid_argument("no metric named " + name);
}

std::string Requirement::describe() const {
  std::ostringstream s;
  s.precision(6);
  if (metric == kCrashedScenarios)
    s << "crashed scenarios <= " << max;
  else if (is_evidence())
    s << "failure probability <= " << max << " at " << 100.0 * confidence << " % confidence";
  else
    s << "p" << percentile << " of " << metric << " <= " << max;
  return s.str();
}

int nearest_rank(double percentile, int n) {
  if (n < 1 || !(percentile > 0.0 && percentile <= 100.0))
    throw std::invalid_argument("nearest_rank: needs n >= 1 and a percentile in (0, 100]");
  // The product is rounded to 12 digits first, so p95 of 20 is rank 19 and not 20 from 0.95 * 20's
  // binary representation.
  const double exact = std::round(percentile * n * 1e10) / 1e12;
  return std::clamp(static_cast<int>(std::ceil(exact)), 1, n);
}

std::vector<Requirement> without_evidence(const std::vector<Requirement>& requirements) {
  std::vector<Requirement> out;
  for (const Requirement& r : requirements)
    if (!r.is_evidence()) out.push_back(r);
  return out;
}

RequirementResult evaluate(const Requirement& req, const std::vector<ScenarioMetrics>& scenarios) {
  if (req.is_evidence()) throw std::invalid_argument("evaluate: " + req.describe() + " is judged over the failures");
  RequirementResult r;
  r.requirement = req;
  if (req.metric == kCrashedScenarios) {
    int crashed = 0;
    for (const ScenarioMetrics& s : scenarios)
      if (s.metrics->crashed && crashed++ == 0) r.scenario = s.index;
    r.value = crashed;
  } else if (!scenarios.empty()) {
    const auto v = ranked(scenarios, req.metric, true);
    const auto& [value, index] = v[static_cast<std::size_t>(nearest_rank(req.percentile, static_cast<int>(v.size())) - 1)];
    r.scenario = index;
    if (std::isfinite(value)) r.value = value;
  } else {
    r.value = 0.0;  // no scenario: nothing exceeds the bound
  }
  if (r.value) {
    r.margin = req.max - *r.value;
    if (req.max > 0.0) r.relative_margin = *r.margin / req.max;
  }
  r.holds = r.value && *r.value <= req.max;
  return r;
}

std::vector<MetricSummary> summarise(const std::vector<ScenarioMetrics>& scenarios, FlightMode mode) {
  std::vector<MetricSummary> out;
  for (const std::string& name : scenario_metric_names(mode)) {
    MetricSummary s;
    s.metric = name;
    const auto v = ranked(scenarios, name, false);
    s.count = static_cast<int>(v.size());
    if (v.empty()) {
      const double nan = std::numeric_limits<double>::quiet_NaN();
      s.mean = s.p50 = s.p95 = s.p99 = s.worst = nan;
    } else {
      // The mean sums in scenario-index order, so it does not depend on how the values were sorted.
      std::vector<std::pair<int, double>> by_index;
      for (const auto& [value, index] : v) by_index.emplace_back(index, value);
      std::sort(by_index.begin(), by_index.end());
      double sum = 0.0;
      for (const auto& [index, value] : by_index) sum += value;
      s.mean = sum / static_cast<double>(v.size());
      auto pick = [&](double p, double& value, int& index) {
        const auto& e = v[static_cast<std::size_t>(nearest_rank(p, s.count) - 1)];
        value = e.first;
        index = e.second;
      };
      pick(50.0, s.p50, s.p50_scenario);
      pick(95.0, s.p95, s.p95_scenario);
      pick(99.0, s.p99, s.p99_scenario);
      pick(100.0, s.worst, s.worst_scenario);
    }
    out.push_back(s);
  }
  return out;
}

double tightest_margin(const std::vector<Requirement>& requirements, const FlightMetrics& m) {
  if (m.crashed) return -std::numeric_limits<double>::infinity();
  double tightest = std::numeric_limits<double>::infinity();
  for (const Requirement& req : requirements) {
    if (req.metric == kCrashedScenarios || req.is_evidence()) continue;
    const double v = scenario_metric(m, req.metric);
    tightest = std::min(tightest, req.max > 0.0 ? (req.max - v) / req.max : -v);
  }
  return tightest;
}

double severity_score(const std::vector<Requirement>& requirements, const FlightMetrics& m,
                      double planned_duration_s) {
  if (m.crashed)
    return -2.0 + (planned_duration_s > 0.0 ? std::clamp(m.crash_time_s / planned_duration_s, 0.0, 1.0) : 0.0);
  double margin = tightest_margin(requirements, m);
  if (std::isinf(margin)) margin = -m.position_rms_error_m;
  return margin >= 0.0 ? margin : margin / (1.0 - margin);
}

}  // namespace quadtune
