// Margins by simulation (workflow/margins.hpp, docs/robust.md §4): the bisection's edge against a
// known threshold, to the step it promises and on the side that holds; the delay search's integer
// edge; and on a flight, the margins found hold and one step beyond them does not.
#include <gtest/gtest.h>

#include <cmath>

#include <nlohmann/json.hpp>

#include "quadtune/workflow/margins.hpp"
#include "test_support.hpp"

namespace quadtune {
namespace {

TEST(Margins, BisectionEndsWithinItsStepOfTheEdgeOnTheSideThatHolds) {
  for (const double edge : {1.37, 1.01, 1.999, 1.5}) {
    const double found = bisect_edge(1.0, 2.0, 6, [&](double g) { return g <= edge; });
    EXPECT_LE(found, edge);
    EXPECT_GT(found, edge - 1.0 / 64.0) << "six halvings of [1, 2] end within 1/64 of the edge " << edge;
  }
  const double down = bisect_edge(1.0, 0.5, 6, [](double g) { return g >= 0.61; });
  EXPECT_GE(down, 0.61);
  EXPECT_LT(down, 0.61 + 0.5 / 64.0);
  EXPECT_EQ(bisect_edge(1.0, 2.0, 6, [](double) { return true; }), 2.0) << "the far end, when it holds";
  EXPECT_EQ(bisect_edge(1.0, 2.0, 6, [](double g) { return g == 1.0; }), 1.0);
}

TEST(Margins, DelaySearchFindsTheLargestTickThatHolds) {
  for (const int edge : {0, 1, 11, 31, 32}) {
    int asked = 0;
    EXPECT_EQ(largest_holding(32, [&](int d) { ++asked; return d <= edge; }), edge);
    EXPECT_LE(asked, 6) << "binary search on 33 values";
  }
}

// The paper's problem with its tuned gains, three scenarios of 3 s: the loop gains and delay found
// hold, and the next step beyond each does not (unless the search's end holds).
TEST(Margins, TheMarginsFoundHoldAndOneStepBeyondFails) {
  ValidationRequest request;
  nlohmann::json problem = test::paper_problem_json();
  problem["flight"]["duration_s"] = 3.0;
  problem["validation"]["scenarios"]["count"] = 3;
  problem["validation"]["requirements"] = nlohmann::json::array(
      {{{"metric", "rms_error.roll"}, {"percentile", 100}, {"max", 0.01}}, {{"metric", "crashed_scenarios"}, {"max", 0}}});
  request.problem_file = test::write_temp_file("margins.json", problem.dump(2));
  request.gains_file = test::source_path("results/paper/gains.json");
  const ValidationJob job = load_validation_job(request, WarningSink());
  MarginOptions options;
  options.count = 3;
  options.gain_max = 8.0;  // beyond the loader's limit for b and k: a wide search
  options.gain_min = 0.05;
  options.max_delay_ticks = 200;
  const Margins m = measure_margins(job, options, 2, nullptr);
  std::printf("loop gain %.4f to %.4f, delay %d ticks, %ld trials\n", m.gain_down, m.gain_up, m.delay_ticks, m.trials);
  ASSERT_TRUE(m.nominal_holds);
  EXPECT_LT(m.gain_down, 1.0);
  EXPECT_GT(m.gain_up, 1.0);
  const auto holds = [&](double gain, int delay) { return requirements_hold(job, 3, gain, delay, 2, nullptr); };
  const double up_step = (options.gain_max - 1.0) / 64.0, down_step = (1.0 - options.gain_min) / 64.0;
  EXPECT_TRUE(holds(m.gain_up, 0));
  EXPECT_TRUE(holds(m.gain_down, 0));
  EXPECT_TRUE(holds(1.0, m.delay_ticks));
  if (m.gain_up < options.gain_max) {
    EXPECT_FALSE(holds(m.gain_up + up_step, 0)) << "one step above the margin";
  }
  // Measured: down 0.629 and 2 ticks, inside the searched ranges (up holds to the end, 8).
  ASSERT_GT(m.gain_down, options.gain_min);
  ASSERT_LT(m.delay_ticks, options.max_delay_ticks);
  EXPECT_FALSE(holds(m.gain_down - down_step, 0)) << "one step below the margin";
  EXPECT_FALSE(holds(1.0, m.delay_ticks + 1)) << "one tick more";
  const nlohmann::ordered_json j = margins_json(m, options);
  EXPECT_EQ(j["loop_gain"]["up"], m.gain_up);
  EXPECT_EQ(j["delay"]["ticks"], m.delay_ticks);
}

}  // namespace
}  // namespace quadtune
