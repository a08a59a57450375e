// The risk measures over the training scenarios (tune/risk_measure.hpp, docs/cost.md §5.3) against
// their definitions: CVaR_alpha is the mean of the worst (1 - alpha) share, with the scenario on
// the share's edge weighed by the part of it inside; the worst case is the costliest scenario;
// and a tuning cost that aggregates so has the aggregate's value, its residual form and a gradient
// that agrees with central differences.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <nlohmann/json.hpp>
#include <vector>

#include "quadtune/io/problem_file.hpp"
#include "quadtune/tune/risk_measure.hpp"
#include "quadtune/tune/tuning_cost.hpp"
#include "test_support.hpp"

namespace quadtune {
namespace {

using nlohmann::json;

CostAggregate cvar(double alpha) { return {RiskMeasure::cvar, alpha}; }

TEST(RiskMeasure, CvarIsTheMeanOfTheWorstShare) {
  const std::vector<double> costs = {1.0, 5.0, 3.0, 4.0};
  EXPECT_DOUBLE_EQ(cvar(0.5).of(costs), (5.0 + 4.0) / 2.0);        // the worst 2 of 4
  EXPECT_DOUBLE_EQ(cvar(0.75).of(costs), 5.0);                     // the worst 1 of 4
  EXPECT_DOUBLE_EQ(cvar(0.0).of(costs), (1.0 + 5.0 + 3.0 + 4.0) / 4.0);  // all of them: the mean
  // 1.6 scenarios: the worst whole, 0.6 of the second worst.
  EXPECT_DOUBLE_EQ(cvar(0.6).of(costs), (5.0 + 0.6 * 4.0) / 1.6);
  const std::vector<double> w = cvar(0.6).weights(costs);
  EXPECT_DOUBLE_EQ(w[1], 1.0 / 1.6);
  EXPECT_DOUBLE_EQ(w[3], 0.6 / 1.6);
  EXPECT_EQ(w[0], 0.0);
  EXPECT_EQ(w[2], 0.0);
  // A share smaller than one scenario is the worst one.
  EXPECT_DOUBLE_EQ(cvar(0.9).of(costs), 5.0);
}

TEST(RiskMeasure, WorstAndMeanAndTies) {
  const std::vector<double> costs = {2.0, 7.0, 7.0, 1.0};
  const CostAggregate worst{RiskMeasure::worst, 0.0};
  EXPECT_EQ(worst.of(costs), 7.0);
  EXPECT_EQ(worst.weights(costs), (std::vector<double>{0.0, 1.0, 0.0, 0.0})) << "ties: the lower index";
  const CostAggregate mean{};
  EXPECT_DOUBLE_EQ(mean.of(costs), 17.0 / 4.0);
  for (const CostAggregate& a : {mean, worst, cvar(0.3), cvar(0.55)}) {
    const std::vector<double> w = a.weights(costs);
    EXPECT_NEAR(std::accumulate(w.begin(), w.end(), 0.0), 1.0, 1e-15);
  }
}

json gain(const std::string& name, const std::vector<std::string>& channels, double lo, double hi) {
  return {{"gain", name}, {"channels", channels}, {"bounds", {lo, hi}}, {"scale", "log"}};
}

// problems/paper.json with 1.5 s flights, four training scenarios, three searched gains and this
// aggregate (absent: the mean).
TunableProblem problem_with(const json& aggregate, const std::string& name) {
  json j = test::paper_problem_json();
  j["flight"]["duration_s"] = 1.5;
  j["tuning"]["training_scenarios"]["count"] = 4;
  j["tuning"]["training_scenarios"]["scenario"]["disturbances"][0]["bound"] = {2.0, 2.0, 2.0, 2.0};
  j["tuning"]["search_space"] = json::array({gain("beta", {"z"}, 0.5, 20), gain("beta", {"roll", "pitch"}, 1, 50),
                                             gain("Gamma", {"z", "roll", "pitch", "yaw"}, 1, 1000)});
  if (!aggregate.is_null()) j["tuning"]["cost"]["aggregate"] = aggregate;
  return load_tunable_problem(test::write_temp_file(name + ".json", j.dump(2)));
}

// Each scenario's own J_s at theta, from the mean cost's residuals (scaled by 1/sqrt(S)).
std::vector<double> scenario_costs(const TuningCost& mean, const std::vector<double>& theta) {
  std::vector<double> costs;
  for (const FlightCost<double>& r : mean.all_residuals(theta.data(), nullptr))
    costs.push_back(r.terms.total() * mean.scenario_count());
  return costs;
}

TEST(RiskMeasure, TheTuningCostIsTheAggregateOfTheScenariosCosts) {
  TunableProblem mean_problem = problem_with(json(), "risk_mean");
  const TuningCost mean(mean_problem.problem, mean_problem.tuning, 2);
  const std::vector<double> theta = {0.4, 0.6, 0.5};
  const std::vector<double> costs = scenario_costs(mean, theta);
  ASSERT_EQ(costs.size(), 4u);
  const double spread = *std::max_element(costs.begin(), costs.end()) - *std::min_element(costs.begin(), costs.end());
  ASSERT_GT(spread, 1e-3 * costs[0]) << "the scenarios must differ for the measures to differ";
  const std::vector<std::pair<json, CostAggregate>> cases = {
      {{{"measure", "cvar"}, {"alpha", 0.5}}, cvar(0.5)},
      {{{"measure", "cvar"}, {"alpha", 0.6}}, cvar(0.6)},
      {{{"measure", "worst"}}, {RiskMeasure::worst, 0.0}}};
  for (const auto& [text, aggregate] : cases) {
    TunableProblem p = problem_with(text, "risk_" + text.dump());
    const TuningCost cost(p.problem, p.tuning, 2);
    const Evaluation e = cost.evaluate(theta, false);
    EXPECT_NEAR(e.cost, aggregate.of(costs), 1e-12 * e.cost) << text.dump();
    double half_r2 = 0.0;
    for (const FlightCost<double>& r : cost.all_residuals(theta.data(), nullptr))
      for (double v : r.residuals) half_r2 += 0.5 * v * v;
    EXPECT_NEAR(half_r2, e.cost, 1e-12 * e.cost) << text.dump() << ": 1/2 sum ||r||^2 is J";
  }
}

TEST(RiskMeasure, CvarGradientMatchesCentralDifferences) {
  TunableProblem p = problem_with({{"measure", "cvar"}, {"alpha", 0.6}}, "risk_gradient");
  const TuningCost cost(p.problem, p.tuning, 2);
  const std::vector<double> theta = {0.4, 0.6, 0.5};
  const Evaluation g = cost.evaluate(theta, true);
  const double h = 1e-6;
  double norm = 0.0;
  for (double v : g.gradient) norm += v * v;
  norm = std::sqrt(norm);
  ASSERT_GT(norm, 0.0);
  for (std::size_t j = 0; j < theta.size(); ++j) {
    std::vector<double> plus = theta, minus = theta;
    plus[j] += h;
    minus[j] -= h;
    const double fd = (cost.evaluate(plus, false).cost - cost.evaluate(minus, false).cost) / (2.0 * h);
    EXPECT_NEAR(g.gradient[j], fd, 1e-5 * std::max(std::abs(fd), 1e-3 * norm)) << "gain " << j;
  }
}

TEST(RiskMeasure, TheProblemFileStatesAlphaForCvarOnly) {
  const auto refused = [](const json& aggregate, const std::string& words) {
    try {
      problem_with(aggregate, "risk_refused");
      ADD_FAILURE() << aggregate.dump() << " was accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
  };
  refused({{"measure", "cvar"}}, "/tuning/cost/aggregate/alpha: missing");
  refused({{"measure", "cvar"}, {"alpha", 1.0}}, "alpha");
  refused({{"measure", "cvar"}, {"alpha", -0.1}}, "alpha");
  refused({{"measure", "worst"}, {"alpha", 0.5}}, "alpha");
  refused({{"measure", "median"}}, "measure");
}

}  // namespace
}  // namespace quadtune
