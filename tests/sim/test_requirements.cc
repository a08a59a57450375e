// Statistics and requirements of a validation (sim/requirements.hpp), against values computed by
// hand: nearest-rank percentiles, crashed scenarios ranked worst, the metric catalogue.
#include <gtest/gtest.h>

#include <cmath>

#include "quadtune/sim/requirements.hpp"

namespace quadtune {
namespace {

// A flight whose metrics are all distinct, so a catalogue entry that reads the wrong field fails.
FlightMetrics distinct_metrics(double base, FlightMode mode = FlightMode::position) {
  FlightMetrics m;
  m.channel_names = {"z", "roll", "pitch", "yaw"};
  if (mode == FlightMode::position) m.channel_names.insert(m.channel_names.end(), {"x", "y"});
  for (std::size_t i = 0; i < m.channel_names.size(); ++i)
    m.channel.push_back({base + 0.01 * static_cast<double>(i), base + 0.1 + 0.01 * static_cast<double>(i), 0.0, 0.0, {}, {}});
  m.position_rms_error_m = base + 0.2;
  m.position_max_error_m = base + 0.3;
  m.saturation_time_s = base + 0.4;
  m.tilt_floor_time_s = base + 0.5;
  m.control_effort_rms = Eigen::Vector4d(base + 0.6, base + 0.61, base + 0.62, base + 0.63);
  m.chattering_total_variation = base + 0.7;
  m.chattering_mean_squared_increment = base + 0.8;
  m.duration_s = 10.0;
  return m;
}

FlightMetrics with_position_rms(double value) {
  FlightMetrics m = distinct_metrics(0.0);
  m.position_rms_error_m = value;
  return m;
}

std::vector<ScenarioMetrics> view(const std::vector<FlightMetrics>& flights) {
  std::vector<ScenarioMetrics> v;
  for (std::size_t i = 0; i < flights.size(); ++i) v.push_back({static_cast<int>(i), &flights[i]});
  return v;
}

TEST(Requirements, NearestRankIsTheCeilingOfPTimesNOverAHundred) {
  EXPECT_EQ(nearest_rank(95.0, 20), 19);   // 19.0 exactly: no rounding up past it
  EXPECT_EQ(nearest_rank(95.0, 21), 20);   // 19.95
  EXPECT_EQ(nearest_rank(50.0, 10), 5);
  EXPECT_EQ(nearest_rank(50.0, 11), 6);
  EXPECT_EQ(nearest_rank(100.0, 7), 7);
  EXPECT_EQ(nearest_rank(1.0, 10), 1);     // 0.1 -> 1
  EXPECT_EQ(nearest_rank(99.9, 1000), 999);
  EXPECT_EQ(nearest_rank(99.0, 1000), 990);
  EXPECT_THROW(nearest_rank(0.0, 10), std::invalid_argument);
  EXPECT_THROW(nearest_rank(50.0, 0), std::invalid_argument);
}

TEST(Requirements, EveryCatalogueNameReadsItsOwnField) {
  const FlightMetrics m = distinct_metrics(1.0);
  const std::vector<std::pair<std::string, double>> expected = {
      {"rms_error.z", 1.0},           {"rms_error.roll", 1.01},       {"rms_error.pitch", 1.02},
      {"rms_error.yaw", 1.03},        {"rms_error.x", 1.04},          {"rms_error.y", 1.05},
      {"max_abs_error.z", 1.1},       {"max_abs_error.roll", 1.11},   {"max_abs_error.pitch", 1.12},
      {"max_abs_error.yaw", 1.13},    {"max_abs_error.x", 1.14},      {"max_abs_error.y", 1.15},
      {"position_rms_error_m", 1.2},  {"position_max_error_m", 1.3},  {"saturation_time_s", 1.4},
      {"tilt_floor_time_s", 1.5},     {"control_effort_rms.u_z_N", 1.6}, {"control_effort_rms.u_roll_Nm", 1.61},
      {"control_effort_rms.u_pitch_Nm", 1.62}, {"control_effort_rms.u_yaw_Nm", 1.63},
      {"chattering_total_variation", 1.7}, {"chattering_mean_squared_increment", 1.8}};
  const auto names = scenario_metric_names(FlightMode::position);
  ASSERT_EQ(names.size(), expected.size());
  for (std::size_t i = 0; i < names.size(); ++i) {
    EXPECT_EQ(names[i], expected[i].first);
    EXPECT_DOUBLE_EQ(scenario_metric(m, expected[i].first), expected[i].second) << expected[i].first;
  }
  EXPECT_EQ(scenario_metric_names(FlightMode::attitude).size(), expected.size() - 4);  // no x, y
  EXPECT_THROW(scenario_metric(m, "rms_error.w"), std::invalid_argument);
  EXPECT_THROW(scenario_metric(m, "control_effort_rms.u_x"), std::invalid_argument);
  EXPECT_THROW(scenario_metric(distinct_metrics(0.0, FlightMode::attitude), "rms_error.x"), std::invalid_argument);
}

TEST(Requirements, APercentileIsTheValueOfOneScenarioAndTiesRankByIndex) {
  // Values 0.5, 0.1, 0.4, 0.1, 0.3 (indices 0..4): ascending 0.1(1) 0.1(3) 0.3(4) 0.4(2) 0.5(0).
  const std::vector<FlightMetrics> f = {with_position_rms(0.5), with_position_rms(0.1), with_position_rms(0.4),
                                        with_position_rms(0.1), with_position_rms(0.3)};
  auto req = [](double p, double max) { return Requirement{"position_rms_error_m", p, max}; };
  RequirementResult r = evaluate(req(60.0, 0.35), view(f));  // rank 3
  EXPECT_EQ(r.scenario, 4);
  EXPECT_DOUBLE_EQ(*r.value, 0.3);
  EXPECT_TRUE(r.holds);
  EXPECT_DOUBLE_EQ(*r.margin, 0.35 - 0.3);
  EXPECT_DOUBLE_EQ(*r.relative_margin, (0.35 - 0.3) / 0.35);
  r = evaluate(req(40.0, 0.05), view(f));  // rank 2: the second 0.1, scenario 3
  EXPECT_EQ(r.scenario, 3);
  EXPECT_FALSE(r.holds);
  EXPECT_DOUBLE_EQ(*r.margin, 0.05 - 0.1);
  r = evaluate(req(100.0, 0.5), view(f));  // the bound itself holds
  EXPECT_EQ(r.scenario, 0);
  EXPECT_TRUE(r.holds);
}

TEST(Requirements, ACrashRanksAboveEveryFlownScenario) {
  std::vector<FlightMetrics> f = {with_position_rms(0.2), with_position_rms(0.01), with_position_rms(0.3),
                                  with_position_rms(0.1)};
  f[1].crashed = true;  // tiny error until an early crash
  f[1].crash_time_s = 1.0;
  RequirementResult r = evaluate({"position_rms_error_m", 75.0, 1.0}, view(f));  // rank 3 of 4: 0.3
  EXPECT_TRUE(r.holds);
  EXPECT_EQ(r.scenario, 2);
  r = evaluate({"position_rms_error_m", 100.0, 1.0}, view(f));  // rank 4: the crash
  EXPECT_FALSE(r.holds);
  EXPECT_FALSE(r.value.has_value());
  EXPECT_EQ(r.scenario, 1);
  r = evaluate({kCrashedScenarios, 100.0, 0.0}, view(f));
  EXPECT_FALSE(r.holds);
  EXPECT_DOUBLE_EQ(*r.value, 1.0);
  EXPECT_EQ(r.scenario, 1);
  EXPECT_TRUE(evaluate({kCrashedScenarios, 100.0, 1.0}, view(f)).holds);
}

TEST(Requirements, AggregatesCoverTheScenariosThatDidNotCrash) {
  std::vector<FlightMetrics> f;
  for (double v : {0.4, 0.1, 9.0, 0.3, 0.2}) f.push_back(with_position_rms(v));
  f[2].crashed = true;
  const auto s = summarise(view(f), FlightMode::position);
  const auto it = std::find_if(s.begin(), s.end(), [](const MetricSummary& m) { return m.metric == "position_rms_error_m"; });
  ASSERT_NE(it, s.end());
  EXPECT_EQ(it->count, 4);
  EXPECT_DOUBLE_EQ(it->mean, (0.4 + 0.1 + 0.3 + 0.2) / 4.0);
  EXPECT_DOUBLE_EQ(it->p50, 0.2);  // rank 2 of 0.1 0.2 0.3 0.4
  EXPECT_EQ(it->p50_scenario, 4);
  EXPECT_DOUBLE_EQ(it->p95, 0.4);
  EXPECT_DOUBLE_EQ(it->worst, 0.4);
  EXPECT_EQ(it->worst_scenario, 0);
  for (auto& m : f) m.crashed = true;
  const auto none = summarise(view(f), FlightMode::position);
  EXPECT_EQ(none.front().count, 0);
  EXPECT_TRUE(std::isnan(none.front().mean));
  EXPECT_EQ(none.front().worst_scenario, -1);
}

TEST(Requirements, TheTightestMarginIsTheSmallestRelativeOne) {
  const FlightMetrics m = distinct_metrics(0.0);  // rms_error.roll 0.01, position 0.2, saturation 0.4
  const std::vector<Requirement> reqs = {{"position_rms_error_m", 95.0, 0.25},  // (0.25-0.2)/0.25 = 0.2
                                         {"saturation_time_s", 100.0, 0.8},     // (0.8-0.4)/0.8 = 0.5
                                         {"rms_error.roll", 100.0, 0.02},       // (0.02-0.01)/0.02 = 0.5
                                         {kCrashedScenarios, 100.0, 0.0}};
  EXPECT_NEAR(tightest_margin(reqs, m), 0.2, 1e-15);
  EXPECT_NEAR(severity_score(reqs, m, 10.0), 0.2, 1e-15);  // a positive margin is its own score
  const std::vector<Requirement> zero_bound = {{"saturation_time_s", 100.0, 0.0}};
  EXPECT_DOUBLE_EQ(tightest_margin(zero_bound, m), -0.4);
  EXPECT_DOUBLE_EQ(severity_score(zero_bound, m, 10.0), -0.4 / 1.4);
  const std::vector<Requirement> only_crashes = {{kCrashedScenarios, 100.0, 0.0}};
  EXPECT_TRUE(std::isinf(tightest_margin(only_crashes, m)));
  EXPECT_DOUBLE_EQ(severity_score(only_crashes, m, 10.0), -0.2 / 1.2);  // minus the position RMS error
}

TEST(Requirements, ACrashScoresBelowEveryFlightThatDidNotCrash) {
  const std::vector<Requirement> reqs = {{"position_rms_error_m", 95.0, 0.01}};
  FlightMetrics far_off = distinct_metrics(0.0);
  far_off.position_rms_error_m = 100.0;  // margin -9999: its score stays above -1
  EXPECT_DOUBLE_EQ(severity_score(reqs, far_off, 10.0), -9999.0 / 10000.0);
  FlightMetrics farther = far_off;
  farther.position_rms_error_m = 200.0;  // a worse flight scores lower, however far off both are
  EXPECT_LT(severity_score(reqs, farther, 10.0), severity_score(reqs, far_off, 10.0));
  EXPECT_LT(severity_score(reqs, far_off, 10.0), severity_score(reqs, distinct_metrics(0.0), 10.0));
  FlightMetrics crashed = distinct_metrics(0.0);
  crashed.crashed = true;
  crashed.crash_time_s = 2.5;  // a quarter of the planned 10 s flight
  crashed.duration_s = 2.5;    // the metrics cover the flight until the crash
  EXPECT_DOUBLE_EQ(severity_score(reqs, crashed, 10.0), -1.75);
  crashed.crash_time_s = 5.0;
  crashed.duration_s = 5.0;
  EXPECT_DOUBLE_EQ(severity_score(reqs, crashed, 10.0), -1.5);  // a later crash is less severe
}

TEST(Requirements, DescribeNamesPercentileMetricAndBound) {
  EXPECT_EQ((Requirement{"rms_error.z", 95.0, 0.05}.describe()), "p95 of rms_error.z <= 0.05");
  EXPECT_EQ((Requirement{kCrashedScenarios, 100.0, 0.0}.describe()), "crashed scenarios <= 0");
}

}  // namespace
}  // namespace quadtune
