// The robust workflow (workflow/robust.hpp, docs/robust.md) against its definition:
//   each round's check flies draws of the check pool no other round flew, disjoint from the
//   training draws and from the set's own scenarios (the final verdict's);
//   the draws a failed check adds are flown by the next round: its starting cost is the cost of
//   the kept gains on the old training scenarios plus exactly those draws, computed here anew;
//   the draws added are the crashed ones and the worst by severity score.
// The problem is problems/paper.json with 2 s flights, trained on held-out draws of
// problems/disturbances/paper.json, with a requirement no flight meets (so every check fails).
#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include <nlohmann/json.hpp>

#include "quadtune/io/scenario_json.hpp"
#include "quadtune/sim/requirements.hpp"
#include "quadtune/workflow/robust.hpp"
#include "test_support.hpp"

namespace quadtune {
namespace {

using nlohmann::json;

RobustPlan small_plan() {
  json j = test::paper_problem_json();
  j["flight"]["duration_s"] = 2.0;
  j["tuning"]["training_scenarios"] = {{"set", test::source_path("problems/disturbances/paper.json")}, {"count", 2}};
  j["tuning"]["search_space"] = json::array(
      {{{"gain", "beta"}, {"channels", {"roll", "pitch"}}, {"bounds", {1.0, 50.0}}, {"scale", "log"}},
       {{"gain", "Gamma"}, {"channels", {"z", "roll", "pitch", "yaw"}}, {"bounds", {1.0, 1000.0}}, {"scale", "log"}}});
  j["tuning"]["optimizer"]["stages"] = json::array({{{"optimizer", "nlopt"},
                                                     {"algorithm", "LN_BOBYQA"},
                                                     {"max_evaluations", 12},
                                                     {"multistart", 1},
                                                     {"ftol_rel", 1e-9},
                                                     {"xtol_rel", 1e-9},
                                                     {"max_time_s", 600.0}}});
  j["validation"]["requirements"] = json::array({{{"metric", "rms_error.roll"}, {"percentile", 95}, {"max", 1e-9}}});
  return plan_robust(test::write_temp_file("robust_small.json", j.dump(2)), "", "");
}

struct Recorder final : RoundSink {
  std::vector<RobustRound> rounds;
  void round_done(const RobustRound& r, const RobustOptions&) override { rounds.push_back(r); }
};

TEST(Robust, EachRoundChecksOnItsOwnHeldOutDrawsAndTheNextFliesTheDrawsAdded) {
  const RobustPlan plan = small_plan();
  RobustOptions options;
  options.rounds = 3;
  options.check_count = 4;
  options.add_worst = 1;
  Recorder recorder;
  const RobustOutcome out = run_robust(plan, options, {"quadtune test", "0"}, 2, nullptr, nullptr, &recorder, nullptr);
  ASSERT_EQ(out.rounds.size(), 3u) << "no check can pass: every round runs";
  ASSERT_EQ(recorder.rounds.size(), 3u);

  // Held out: the sample indices (pool p, draw i: p 2^24 + i / G) of training, checks and verdict.
  std::set<long> flown;
  for (const Scenario& s : plan.tunable.tuning.training_scenarios()) {
    EXPECT_GE(s.sample_index(), 1L * kPoolStride);
    EXPECT_LT(s.sample_index(), 2L * kPoolStride);
    flown.insert(s.sample_index());
  }
  for (const RobustRound& r : out.rounds) {
    EXPECT_EQ(r.check_first, (r.round - 1) * options.check_count);
    EXPECT_EQ(r.check_count, options.check_count);
    for (int d = r.check_first; d < r.check_first + r.check_count; ++d) {
      const long sample = plan.set.draw_held_out(DrawPool::check, d).scenario.sample_index();
      EXPECT_GE(sample, 2L * kPoolStride) << "check draw " << d << " is no training draw nor the set's own";
      EXPECT_TRUE(flown.insert(sample).second) << "check draw " << d << " was flown before";
    }
  }

  // Round 2 starts from round 1's gains on round 1's training scenarios plus the draws added, with
  // round 1's normalisers: its starting cost, computed here anew.
  const RobustRound& first = out.rounds[0];
  ASSERT_FALSE(first.check.passed());
  ASSERT_EQ(first.added.size(), 1u) << "no crash: the one worst draw";
  EXPECT_EQ(out.rounds[1].training_scenarios, first.training_scenarios + 1);
  TuningSpec spec = plan.tunable.tuning;
  const TuningCost first_cost(plan.tunable.problem, spec, 1);
  spec.normalisers = first_cost.context().normalisers;
  for (int d : first.added) spec.training_set->scenarios.push_back(plan.set.draw_held_out(DrawPool::check, d).scenario);
  Problem from_first = plan.tunable.problem;
  from_first.gain_set = first.gains;
  const TuningCost second_cost(from_first, spec, 2);
  EXPECT_EQ(second_cost.evaluate(second_cost.start(), false).cost, out.rounds[1].cost_start);

  // The draw added is the check's worst (the lowest severity score among draws that did not crash).
  const HeldOutDraws draws(plan.set, DrawPool::check, first.check_first, first.check_count);
  const auto outcomes = fly_on_every_process(plan.tunable.problem, first.gains, draws, draws.size(), 1,
                                             SingleProcess(), nullptr);
  int worst = 0;
  for (int k = 1; k < static_cast<int>(outcomes.size()); ++k)
    if (severity_score(plan.requirements, outcomes[k].metrics, 2.0) <
        severity_score(plan.requirements, outcomes[worst].metrics, 2.0))
      worst = k;
  EXPECT_EQ(first.added[0], first.check_first + worst);
  EXPECT_EQ(first.check.worst_scenario, worst);

  // The kept round: none passed, so the best check (fewest crashes, then the highest worst score).
  for (const RobustRound& r : out.rounds)
    EXPECT_LE(r.worst_score, out.rounds[static_cast<std::size_t>(out.chosen)].worst_score + 0.0);
}

}  // namespace
}  // namespace quadtune
