// The tuned gain sets committed under results/ still load, were produced from the problem file as
// it is now (its SHA-256), differ from the starting gain set only in the searched gains, and still
// beat their problem's starting cost; the costs the tuner recorded in report.json are what the
// committed gains cost now (the simulator and cost have not drifted since they were tuned).
#include <gtest/gtest.h>

#include <cstdio>

#include "quadtune/runtime/gain_set_file.hpp"
#include "quadtune/io/problem_file.hpp"
#include "quadtune/tune/tuning_cost.hpp"
#include "test_support.hpp"

namespace quadtune {
namespace {

class ShippedResult : public testing::TestWithParam<const char*> {};

TEST_P(ShippedResult, LoadsAndBeatsTheStartingCost) {
  const std::string name = GetParam();
  TunableProblem tunable = load_tunable_problem(test::source_path("problems/" + name + ".json"));
  const Problem& problem = tunable.problem;
  const TuningSpec& spec = tunable.tuning;
  const GainSet tuned = load_gain_set(test::source_path("results/" + name + "/gains.json"));
  EXPECT_EQ(tuned.provenance.problem, problem.name);
  EXPECT_EQ(tuned.provenance.problem_sha256, problem.sha256) << "the problem changed since it was tuned: run "
                                                                "quadtune tune --problem problems/" << name << ".json";
  EXPECT_EQ(tuned.type, problem.gain_set.type);
  EXPECT_EQ(tuned.mode, problem.gain_set.mode);

  // Only searched gains may differ, each within its bounds.
  ControllerGains<double> expected = problem.gain_set.gains;
  for (const SearchParameter& p : spec.space.parameters) {
    for (int c : p.channel_indices) {
      const double v = tuned.gains.channel[static_cast<std::size_t>(c)](p.gain_index);
      EXPECT_GE(v, p.lo) << p.label();
      EXPECT_LE(v, p.hi) << p.label();
      expected.channel[static_cast<std::size_t>(c)](p.gain_index) = v;
    }
    if (p.outer_loop) expected.outer(p.gain_index) = tuned.gains.outer(p.gain_index);
  }
  for (std::size_t c = 0; c < 4; ++c) EXPECT_EQ(tuned.gains.channel[c], expected.channel[c]) << "channel " << c;
  EXPECT_EQ(tuned.gains.outer, expected.outer);

  const TuningCost cost(problem, spec, 2);
  const Evaluation start = cost.evaluate(cost.start(), false);
  const Evaluation after = cost.evaluate_gains(tuned.gains);
  std::printf("%s: starting cost %.6g, committed tuned cost %.6g\n", name.c_str(), start.cost, after.cost);
  EXPECT_EQ(after.crashed, 0);
  EXPECT_LT(after.cost, start.cost);
  const nlohmann::json report = JsonReader::parse_file(test::source_path("results/" + name + "/report.json"));
  const double recorded_before = report["cost_before"]["total"].get<double>();
  const double recorded_after = report["cost_after"]["total"].get<double>();
  // Measured: the starting costs agree to 1e-12 relative, the tuned costs of three problems too;
  // hummingbird_waypoints' tuned cost differs by 6.5e-7 relative (its best point is recorded
  // from the optimizer's own evaluation; not yet explained). A changed law or plant moves these far
  // more.
  EXPECT_NEAR(start.cost, recorded_before, 1e-12 * recorded_before) << "re-tune: the starting cost changed";
  EXPECT_NEAR(after.cost, recorded_after, 1e-6 * recorded_after) << "re-tune: the tuned cost changed";
}

INSTANTIATE_TEST_SUITE_P(Problems, ShippedResult,
                         testing::Values("paper", "x500_figure_eight", "crazyflie2_circle", "hummingbird_waypoints",
                                         "crazyflie2_circle_se3", "x500_figure_eight_se3"));

}  // namespace
}  // namespace quadtune
