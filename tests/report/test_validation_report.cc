// What the validation figures state (report/validation_report.hpp), read from their gnuplot
// scripts: each distribution's x axis names the metric and its unit, the bound lines are named in
// the legend by their colour (holds, fails), and a requirement whose rank reached a crash is
// marked "crashed" on the margins figure instead of standing as a plain bar at twice its bound.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "quadtune/report/validation_report.hpp"

namespace quadtune {
namespace {

ScenarioOutcome flight(int index, double position_rms_m, bool crashed) {
  ScenarioOutcome o;
  o.index = index;
  FlightMetrics& m = o.metrics;
  m.channel_names = {"z", "roll", "pitch", "yaw", "x", "y"};
  for (int i = 0; i < 6; ++i) m.channel.push_back({0.01 * (i + 1), 0.02 * (i + 1), 0.0, 0.0, std::nullopt, std::nullopt});
  m.position_rms_error_m = position_rms_m;
  m.crashed = crashed;
  return o;
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

TEST(ValidationFigures, AxesNameTheirUnitBoundsHaveALegendAndCrashesAreMarked) {
  const std::vector<ScenarioOutcome> outcomes = {flight(0, 0.02, false), flight(1, 0.05, false), flight(2, 0.0, true)};
  std::vector<Requirement> requirements(3);
  requirements[0] = {"position_rms_error_m", 50.0, 0.10};  // p50 of the two flown and the crash: 0.05, holds
  requirements[1] = {"rms_error.roll", 50.0, 0.001};       // 0.02 rad: fails
  requirements[2] = {"position_rms_error_m", 100.0, 0.10}; // the rank reaches the crash of scenario 2
  const ValidationVerdict verdict = judge(outcomes, requirements, FlightMode::position, 10.0);
  ASSERT_TRUE(verdict.requirements[0].holds);
  ASSERT_FALSE(verdict.requirements[1].holds);
  ASSERT_FALSE(verdict.requirements[2].value);

  const std::string d = distributions_script(outcomes, verdict, FlightMode::position, "t");
  EXPECT_TRUE(contains(d, "set xlabel 'position_rms_error_m (m)'")) << d;
  EXPECT_TRUE(contains(d, "set xlabel 'rms_error.roll (rad)'"));
  EXPECT_TRUE(contains(d, "set xlabel 'rms_error.x (m)'"));
  // The position panel has a bound that holds and one that fails; roll's fails only; z's has none.
  const std::size_t position = d.find("set title 'position_rms_error_m'"), roll = d.find("set title 'rms_error.roll'");
  const std::size_t z = d.find("set title 'rms_error.z'");
  ASSERT_LT(position, z);
  const std::string position_panel = d.substr(position, d.find("set title", position + 1) - position);
  EXPECT_TRUE(contains(position_panel, "title 'bound, holds'") && contains(position_panel, "title 'bound, fails'"));
  const std::string roll_panel = d.substr(roll, d.find("set title", roll + 1) - roll);
  EXPECT_TRUE(contains(roll_panel, "title 'bound, fails'") && !contains(roll_panel, "bound, holds"));
  const std::string z_panel = d.substr(z, d.find("set title", z + 1) - z);
  EXPECT_FALSE(contains(z_panel, "bound,"));

  const std::string m = margins_script(verdict, "t");
  EXPECT_TRUE(contains(m, "set label 3 'crashed (scenario 2)' at 2, 1 center rotate by 90")) << m;
  EXPECT_FALSE(contains(m, "set label 1 ") || contains(m, "set label 2 "));
  EXPECT_LT(m.find("set label 3"), m.find("plot $m"));
}

}  // namespace
}  // namespace quadtune
