// The Jet Jacobian beyond kMaxJetGains (tune/jet_cost.hpp) against mathematics:
//   taken in 16-column blocks, it equals narrower Jets' columns bit for bit;
//   at 68 gains, the cost's gradient built from it agrees with central differences of the flown
//   cost.
// (tests/tune/test_tuning.cc checks the one-flight Jet gradient against central differences.)
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "quadtune/core/strict_json.hpp"
#include "quadtune/io/problem_file.hpp"
#include "quadtune/tune/jet_cost.hpp"
#include "quadtune/tune/tuning_cost.hpp"
#include "test_support.hpp"

namespace quadtune {
namespace {

using nlohmann::json;

std::string write_problem(const json& j, const std::string& name) {
  return test::write_temp_file(name + ".json", j.dump(2));
}

// The first per_channel (at most 17) of every channel's beta, Gamma, sigma, rho, lambda, boundary
// layer, L0, kappa, Delta, RBF width and scales, L_min, L_max, c_min, c_max and exponent, each
// searched in its own channel within [v / 2, 2 v] of the gain set's value (the exponent within
// [0.55, 0.95]): 4 x per_channel coordinates.
json untied_space(const json& gain_set, int per_channel) {
  static const char* names[] = {"beta",     "Gamma",       "sigma",       "rho",   "lambda", "boundary_layer",
                                "L0",       "kappa",       "Delta",       "rbf_width", "rbf_scale_x",
                                "rbf_scale_v", "L_min",    "L_max",       "c_min", "c_max",  "exponent"};
  json space = json::array();
  for (int k = 0; k < per_channel; ++k)
    for (const char* c : {"z", "roll", "pitch", "yaw"}) {
      const double v = gain_set["channels"][c][names[k]].get<double>();
      if (std::string(names[k]) == "exponent")
        space.push_back({{"gain", "exponent"}, {"channels", {c}}, {"bounds", {0.55, 0.95}}, {"scale", "linear"}});
      else
        space.push_back({{"gain", names[k]}, {"channels", {c}}, {"bounds", {v / 2.0, v * 2.0}}, {"scale", "log"}});
    }
  return space;
}

// The paper problem flying `duration_s` with one training scenario, searching the 4 x per_channel
// gains of untied_space.
json untied_gains(int per_channel, double duration_s) {
  const json gain_set = JsonReader::parse_file(test::source_path("problems/gainsets/paper_nntsmc.json"));
  json j = test::paper_problem_json();
  j["flight"]["duration_s"] = duration_s;
  j["tuning"]["training_scenarios"]["count"] = 1;
  j["tuning"]["search_space"] = untied_space(gain_set, per_channel);
  return j;
}

// More than 16 gains (Ceres, the sensitivity report and the gradient take the Jacobian in 16-column
// blocks and a narrower last one): each column equals a narrower Jet's bit for bit: 44 gains,
// blocks 0-15, 16-31 and 32-43 (a 12-wide Jet).
TEST(JetJacobian, InSixteenColumnBlocksEqualsNarrowerJets) {
  const TunableProblem all = load_tunable_problem(write_problem(untied_gains(11, 0.5), "blocks44"));
  const TuningCost cost(all.problem, all.tuning, 1);
  ASSERT_EQ(cost.dimension(), 44);
  std::vector<double> blocks;
  const FlightCost<double> f = flight_cost_with_jacobian(cost.context(), cost.scenarios()[0], cost.space(),
                                                         cost.start().data(), blocks);
  const std::size_t m = f.residuals.size(), n = 44;
  ASSERT_EQ(blocks.size(), m * n);
  // Every column, four at a time, each four in a 4-wide Jet flight with the other gains fixed.
  for (int first = 0; first < 44; first += 4) {
    std::vector<double> part;
    jet_flight_cost<4>(cost.context(), cost.scenarios()[0], cost.space(), cost.start().data(), part, first);
    for (std::size_t i = 0; i < m; ++i)
      for (int c = first; c < first + 4; ++c)
        EXPECT_EQ(blocks[i * n + static_cast<std::size_t>(c)], part[i * n + static_cast<std::size_t>(c)]) << i << " " << c;
  }
}

TEST(JetJacobian, AtSixtyEightGainsTheGradientMatchesCentralDifferences) {
  TunableProblem t = load_tunable_problem(write_problem(untied_gains(17, 2.0), "sixtyeight"));
  t.problem.gain_set.structure.switching = SwitchingFunction::tanh;  // smooth: differences are exact to ~1e-7
  t.problem.gain_set.structure.power_smoothing = 1e-3;
  const TuningCost cost(t.problem, t.tuning, 1);
  ASSERT_EQ(cost.dimension(), 68);
  std::vector<double> theta = cost.start();
  for (std::size_t k = 0; k < theta.size(); ++k) theta[k] += 0.1 * std::sin(static_cast<double>(k));  // off the start
  const Evaluation g = cost.evaluate(theta, true);
  const Evaluation f = cost.evaluate(theta, false);
  EXPECT_EQ(f.crashed, 0);
  EXPECT_NEAR(g.cost, f.cost, 1e-9 * f.cost) << "the Jet flight's value is the double flight's";
  double norm = 0.0;
  for (double v : g.gradient) norm += v * v;
  norm = std::sqrt(norm);
  EXPECT_GT(norm, 0.0);
  const double h = 1e-6;
  double worst = 0.0;
  for (std::size_t k = 0; k < theta.size(); ++k) {
    std::vector<double> plus = theta, minus = theta;
    plus[k] += h;
    minus[k] -= h;
    const double fd = (cost.evaluate(plus, false).cost - cost.evaluate(minus, false).cost) / (2.0 * h);
    const double difference = std::abs(g.gradient[k] - fd) / std::max(std::abs(g.gradient[k]), 1e-3 * norm);
    if (std::isnan(difference) || difference > worst) worst = difference;  // a NaN stays
  }
  std::printf("68 gains: worst relative error against central differences %.2e (|g| %.3g)\n", worst, norm);
  // The differences' own error is about 1e-8 in every component (the flight's cost carries ~1e-14
  // of rounding, divided by 2h), relative to the floor 1e-3 |g|.
  EXPECT_LT(worst, 2e-5);
}

}  // namespace
}  // namespace quadtune
