// The tuner (tune/*.hpp) against mathematics, not against earlier output:
//   the residual form 1/2 sum_s ||r_s||^2 is the scalar cost, term by term;
//   the Jet gradient of the whole-flight cost agrees with central differences;
//   NLopt and Ceres find the optimum of a one-gain problem located by a dense scan;
//   a diverging candidate costs a finite crash penalty with a finite gradient;
//   the same seed gives the same result, on any thread count;
//   the search space is loaded strictly, with messages that name the rule.
// Problems are problems/paper.json (paper airframe, ideal motors) with short flights, written to
// testing::TempDir() with absolute airframe and gain-set paths.
#include <gtest/gtest.h>
#include <nlopt.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <tuple>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "quadtune/runtime/gain_set_file.hpp"
#include "quadtune/io/problem_file.hpp"
#include "quadtune/tune/nlopt_names.hpp"
#include "quadtune/tune/sensitivity.hpp"
#include "quadtune/tune/tuner.hpp"
#include "test_support.hpp"

namespace quadtune {
namespace {

using nlohmann::json;

// problems/paper.json with its relative paths made absolute, so that a copy loads from anywhere.
json paper_json() { return test::paper_problem_json(); }

std::string write_problem(const json& j, const std::string& name) {
  return test::write_temp_file(name + ".json", j.dump(2));
}

// load_tunable_problem must refuse the file at `path` with a message naming it and saying `words`.
void expect_refused(const std::string& path, const std::string& words) {
  try {
    load_tunable_problem(path);
    ADD_FAILURE() << path << " was accepted (expected: " << words << ")";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
  }
}

json gain(const std::string& name, const std::vector<std::string>& channels, double lo, double hi, bool log) {
  return {{"gain", name}, {"channels", channels}, {"bounds", {lo, hi}}, {"scale", log ? "log" : "linear"}};
}

json sine(double amplitude) {
  return {{"type", "sines"},
          {"offset", 0.0},
          {"terms", json::array({{{"amplitude", amplitude}, {"frequency_radps", 1.0}, {"phase_rad", 0.0}}})}};
}
json hold() { return {{"type", "hold"}, {"value", 0.0}}; }

// The paper problem with `duration_s` flights, `count` training scenarios and this search space.
json short_problem(const json& search_space, double duration_s, int count) {
  json j = paper_json();
  j["flight"]["duration_s"] = duration_s;
  j["tuning"]["training_scenarios"]["count"] = count;
  j["tuning"]["search_space"] = search_space;
  j["tuning"]["cost"].erase("normalisers_from");  // the training scenarios' own (docs/cost.md §3)
  return j;
}

StageSpec nlopt_stage(const std::string& algorithm, long evaluations) {
  StageSpec s;
  s.kind = OptimizerKind::nlopt;
  s.algorithm = algorithm;
  s.max_evaluations = evaluations;
  s.ftol_rel = 1e-12;
  s.xtol_rel = 1e-8;
  s.max_time_s = 120.0;  // never the binding budget: a time limit would make runs differ
  return s;
}

StageSpec ceres_stage(CeresJacobian jacobian, int iterations) {
  StageSpec s;
  s.kind = OptimizerKind::ceres;
  s.method = CeresMethod::levenberg_marquardt;
  s.jacobian = jacobian;
  s.max_iterations = iterations;
  s.function_tolerance = 1e-12;
  s.max_time_s = 120.0;
  return s;
}

double relative(double a, double b) { return std::abs(a - b) / std::max(std::abs(b), 1e-300); }

// ---- 1. the residual form -----------------------------------------------------------------------

TEST(TuningCost, HalfTheSquaredResidualsIsTheCostTermByTerm) {
  // Two scenarios, four searched gains; points inside the box, on its corners and one that
  // crashes (beta[roll,pitch] = 1e4), so the saturation and crash residuals are covered too.
  const json space =
      json::array({gain("beta", {"z"}, 0.5, 20, true), gain("beta", {"roll", "pitch"}, 1, 1e4, true),
                   gain("Gamma", {"z", "roll", "pitch", "yaw"}, 1, 1000, true),
                   gain("boundary_layer", {"z"}, 0.005, 0.5, true)});
  TunableProblem tunable = load_tunable_problem(write_problem(short_problem(space, 2.0, 2), "residual_form"));
  const Problem& problem = tunable.problem;
  const TuningSpec& spec = tunable.tuning;
  const TuningCost cost(problem, spec, 1);

  // 12 residuals per window of 50 ticks (4 channels x track, effort, chatter), then saturation
  // and crash: 2001 ticks make ceil(2001 / 50) = 41 windows.
  const int windows = 41;
  ASSERT_EQ(cost.residuals_per_scenario(), 12 * windows + 2);

  std::vector<std::vector<double>> points = {cost.start(), {0.2, 0.3, 0.4, 0.5}, {0.8, 0.1, 0.9, 0.3},
                                             {0.0, 0.0, 0.0, 0.0}, {1.0, 0.35, 1.0, 1.0}, {0.5, 1.0, 0.5, 0.5}};
  bool saw_crash = false, saw_saturation = false;
  double worst = 0.0;
  for (const std::vector<double>& theta : points) {
    const Evaluation e = cost.evaluate(theta, false);
    const std::vector<FlightCost<double>> results = cost.all_residuals(theta.data(), nullptr);
    ASSERT_EQ(results.size(), 2u);
    double half_r2 = 0.0, scenario_totals = 0.0;
    CostTerms by_layout;
    for (const FlightCost<double>& r : results) {
      ASSERT_EQ(r.residuals.size(), static_cast<std::size_t>(cost.residuals_per_scenario()));
      for (double v : r.residuals) half_r2 += 0.5 * v * v;
      scenario_totals += r.terms.total();
      for (int w = 0; w < windows; ++w) {
        for (int c = 0; c < 4; ++c) {
          const std::size_t i = static_cast<std::size_t>(12 * w + 3 * c);
          by_layout.track += 0.5 * r.residuals[i] * r.residuals[i];
          by_layout.effort += 0.5 * r.residuals[i + 1] * r.residuals[i + 1];
          by_layout.chatter += 0.5 * r.residuals[i + 2] * r.residuals[i + 2];
        }
      }
      const std::size_t sat = static_cast<std::size_t>(12 * windows);
      by_layout.saturation += 0.5 * r.residuals[sat] * r.residuals[sat];
      by_layout.crash += 0.5 * r.residuals[sat + 1] * r.residuals[sat + 1];
      if (r.crashed) saw_crash = true;
    }
    std::printf("theta [%.2f %.2f %.2f %.2f]: J = %.12g, 1/2 sum ||r||^2 = %.12g (rel %.1e), saturation %.3g, "
                "crashed %d\n",
                theta[0], theta[1], theta[2], theta[3], e.cost, half_r2, relative(half_r2, e.cost), e.terms.saturation,
                e.crashed);
    if (e.terms.saturation > 0.0) saw_saturation = true;
    worst = std::max(worst, relative(half_r2, e.cost));
    ASSERT_TRUE(std::isfinite(e.cost));
    EXPECT_NEAR(half_r2, e.cost, 1e-12 * e.cost);
    EXPECT_NEAR(scenario_totals, e.cost, 1e-12 * e.cost);
    EXPECT_NEAR(e.terms.total(), e.cost, 1e-12 * e.cost);
    EXPECT_NEAR(by_layout.track, e.terms.track, 1e-12 * e.cost);
    EXPECT_NEAR(by_layout.effort, e.terms.effort, 1e-12 * e.cost);
    EXPECT_NEAR(by_layout.chatter, e.terms.chatter, 1e-12 * e.cost);
    EXPECT_NEAR(by_layout.saturation, e.terms.saturation, 1e-12 * e.cost);
    EXPECT_NEAR(by_layout.crash, e.terms.crash, 1e-12 * e.cost);
  }
  std::printf("worst relative difference of 1/2 sum ||r||^2 from J: %.2e\n", worst);
  EXPECT_TRUE(saw_crash) << "the point with beta[roll,pitch] = 1e4 was meant to crash";
  EXPECT_TRUE(saw_saturation) << "and to saturate its rotors";
}

TEST(TuningCost, EachTermStartsAtItsWeight) {
  // flight_cost.hpp: the normalisers are the starting gains' own means, "so each term starts at
  // 1" times its weight. Track and effort normalisers here are far above their floors (1 mm,
  // 1 % of m g or of I * 1 rad/s^2), so at the starting gains track = w_track, effort = w_effort.
  const json space = json::array({gain("beta", {"z"}, 0.5, 20, true)});
  TunableProblem tunable = load_tunable_problem(write_problem(short_problem(space, 2.0, 1), "start_terms"));
  const Problem& problem = tunable.problem;
  const TuningSpec& spec = tunable.tuning;
  const TuningCost cost(problem, spec, 1);
  const CostNormalisers& n = cost.context().normalisers;
  const VehicleParameters& nominal = problem.gain_set.nominal;
  for (int c = 0; c < 4; ++c) {
    ASSERT_GT(n.track(c), 10.0 * 1e-6) << "channel " << c << " is at its tracking floor: pick another problem";
    const double effort_floor = c == 0 ? std::pow(0.01 * nominal.mass_kg * nominal.gravity_mps2, 2)
                                       : std::pow(0.01 * nominal.nominal_c()(c), 2);
    ASSERT_GT(n.effort(c), 10.0 * effort_floor) << "channel " << c << " is at its effort floor";
  }
  const Evaluation start = cost.evaluate(cost.start(), false);
  std::printf("at the start: track %.9f (weight %g), effort %.9f (weight %g)\n", start.terms.track, spec.weights.track,
              start.terms.effort, spec.weights.effort);
  EXPECT_NEAR(start.terms.track, spec.weights.track, 1e-9 * spec.weights.track);
  EXPECT_NEAR(start.terms.effort, spec.weights.effort, 1e-9 * spec.weights.effort);
}

TEST(TuningCost, SharedNormalisersEqualToTheOwnGiveTheSameBits) {
  // docs/cost.md §3: cost.normalisers replaces the starting flights' means. Stated equal to them,
  // the cost and its gradient are the same bits; stated from a file, they are read key by key.
  const json space = json::array({gain("beta", {"z"}, 0.5, 20, true), gain("Gamma", {"z", "roll", "pitch", "yaw"}, 1, 1000, true)});
  TunableProblem own = load_tunable_problem(write_problem(short_problem(space, 1.0, 2), "own_normalisers"));
  const TuningCost by_own(own.problem, own.tuning, 2);
  const CostNormalisers n = by_own.context().normalisers;
  json stated = short_problem(space, 1.0, 2);
  stated["tuning"]["cost"]["normalisers"] = {{"track", {n.track(0), n.track(1), n.track(2), n.track(3)}},
                                             {"effort", {n.effort(0), n.effort(1), n.effort(2), n.effort(3)}},
                                             {"chatter", n.chatter}};
  TunableProblem shared = load_tunable_problem(write_problem(stated, "shared_normalisers"));
  ASSERT_TRUE(shared.tuning.normalisers.has_value());
  const TuningCost by_shared(shared.problem, shared.tuning, 1);
  for (int c = 0; c < 4; ++c) {
    EXPECT_EQ(by_shared.context().normalisers.track(c), n.track(c)) << c;
    EXPECT_EQ(by_shared.context().normalisers.effort(c), n.effort(c)) << c;
  }
  EXPECT_EQ(by_shared.context().normalisers.chatter, n.chatter);
  for (const std::vector<double>& theta : {by_own.start(), std::vector<double>{0.3, 0.7}, std::vector<double>{0.8, 0.2}}) {
    const Evaluation a = by_own.evaluate(theta, true), b = by_shared.evaluate(theta, true);
    EXPECT_EQ(std::memcmp(&a.cost, &b.cost, sizeof a.cost), 0) << a.cost << " vs " << b.cost;
    ASSERT_EQ(a.gradient.size(), b.gradient.size());
    for (std::size_t j = 0; j < a.gradient.size(); ++j) EXPECT_EQ(a.gradient[j], b.gradient[j]) << j;
    EXPECT_EQ(a.terms.track, b.terms.track);
    EXPECT_EQ(a.terms.effort, b.terms.effort);
    EXPECT_EQ(a.terms.chatter, b.terms.chatter);
  }
  // Twice the own tracking normaliser in every channel halves the tracking term, nothing else.
  json doubled = stated;
  for (int c = 0; c < 4; ++c) doubled["tuning"]["cost"]["normalisers"]["track"][static_cast<std::size_t>(c)] = 2.0 * n.track(c);
  TunableProblem twice = load_tunable_problem(write_problem(doubled, "doubled_normalisers"));
  const TuningCost by_twice(twice.problem, twice.tuning, 1);
  const Evaluation a = by_own.evaluate(by_own.start(), false), b = by_twice.evaluate(by_own.start(), false);
  EXPECT_NEAR(b.terms.track, 0.5 * a.terms.track, 1e-12 * a.terms.track);
  EXPECT_EQ(b.terms.effort, a.terms.effort);
  EXPECT_EQ(b.terms.chatter, a.terms.chatter);
  // Rules: positive, four per vector, no unknown key; the message names the file and the field.
  for (const auto& [key, value, words] :
       std::vector<std::tuple<std::string, json, std::string>>{{"chatter", 0.0, "/tuning/cost/normalisers/chatter"},
                                                               {"track", json::array({1, 1, 1}), "/tuning/cost/normalisers/track"},
                                                               {"effort", json::array({1, -1, 1, 1}), "/tuning/cost/normalisers/effort"},
                                                               {"speed", 1.0, "/tuning/cost/normalisers/speed"}}) {
    json bad = stated;
    bad["tuning"]["cost"]["normalisers"][key] = value;
    expect_refused(write_problem(bad, "bad_normalisers_" + key), words);
  }
}

TEST(TuningCost, NominalNormalisersComeFromTheNominalFlightAloneWhateverTheTrainingSet) {
  // docs/cost.md §3: with normalisers_from "nominal_scenario" the normalisers are the floored means
  // of the starting gains' one flight on the nominal scenario, so tunes on 2 and on 3 training
  // scenarios minimise the same weighting; by default they are the training flights' mean.
  const json space = json::array({gain("beta", {"z"}, 0.5, 20, true)});
  const auto normalisers_of = [&](int count, const char* from) {
    json j = short_problem(space, 1.0, count);
    if (from) j["tuning"]["cost"]["normalisers_from"] = from;
    TunableProblem t = load_tunable_problem(write_problem(j, std::string("normalisers_from_") + std::to_string(count)));
    const TuningCost cost(t.problem, t.tuning, 2);
    const ControllerGains<double> start = t.tuning.space.gains<double>(t.problem.gain_set.gains, cost.start().data());
    CostContext unnormalised = cost.context();  // as the constructor flies its starting flights
    unnormalised.normalisers = CostNormalisers{};
    const FlightCost<double> nominal = flight_cost<double>(unnormalised, Scenario::nominal(), start);
    return std::pair{cost.context().normalisers, normalisers_from({nominal.means}, t.problem.gain_set.nominal)};
  };
  for (int count : {2, 3}) {
    const auto [n, expected] = normalisers_of(count, "nominal_scenario");
    for (int c = 0; c < 4; ++c) {
      EXPECT_EQ(n.track(c), expected.track(c)) << count << " scenarios, channel " << c;
      EXPECT_EQ(n.effort(c), expected.effort(c)) << count << " scenarios, channel " << c;
    }
    EXPECT_EQ(n.chatter, expected.chatter);
    const auto [own, nominal_flight] = normalisers_of(count, nullptr);  // the training flights' mean differs
    EXPECT_NE(own.track(0), nominal_flight.track(0)) << "the training scenarios fly like the nominal one: pick others";
    EXPECT_NE(own.effort(1), nominal_flight.effort(1));
  }
  // Rules: one of the two names, and never beside stated normalisers.
  for (const auto& [value, stated, words] : std::vector<std::tuple<json, bool, std::string>>{
           {"nominal", false, "/tuning/cost/normalisers_from"},
           {"nominal_scenario", true, "must be absent when normalisers are stated"}}) {
    json bad = short_problem(space, 1.0, 2);
    bad["tuning"]["cost"]["normalisers_from"] = value;
    if (stated) bad["tuning"]["cost"]["normalisers"] = {{"track", {1, 1, 1, 1}}, {"effort", {1, 1, 1, 1}}, {"chatter", 1}};
    expect_refused(write_problem(bad, std::string("bad_normalisers_from_") + (stated ? "stated" : "name")), words);
  }
}

// ---- 2. the Jet gradient ------------------------------------------------------------------------

// Worst relative error of evaluate(theta, true).gradient against central differences of the
// scalar cost, per component relative to max(|g_j|, 1e-3 ||g||).
double worst_gradient_error(SwitchingFunction switching, double power_smoothing, const char* name) {
  // Five gains: the 8-wide Jet. Gains of the surface, the estimator, the boundary layer and the
  // filters, in several channels.
  const json space =
      json::array({gain("beta", {"z"}, 0.5, 20, true), gain("beta", {"roll", "pitch"}, 1, 50, true),
                   gain("Gamma", {"z", "roll", "pitch", "yaw"}, 1, 1000, true),
                   gain("boundary_layer", {"z"}, 0.005, 0.5, true),
                   gain("lambda", {"z", "roll", "pitch", "yaw"}, 0.002, 0.1, true)});
  TunableProblem tunable = load_tunable_problem(write_problem(short_problem(space, 2.0, 1), std::string("gradient_") + name));
  Problem& problem = tunable.problem;
  problem.gain_set.structure.switching = switching;
  problem.gain_set.structure.power_smoothing = power_smoothing;
  const TuningSpec& spec = tunable.tuning;
  const TuningCost cost(problem, spec, 1);
  const std::vector<std::vector<double>> points = {
      {0.3, 0.6, 0.5, 0.4, 0.45}, {0.7, 0.35, 0.25, 0.65, 0.6}, {0.5, 0.8, 0.7, 0.2, 0.3}};
  const double h = 1e-6;  // in theta: truncation ~h^2, rounding ~1e-16 J / h, both far below 1e-5
  double worst = 0.0;
  for (const std::vector<double>& theta : points) {
    const Evaluation g = cost.evaluate(theta, true);
    const Evaluation f = cost.evaluate(theta, false);
    EXPECT_EQ(g.crashed, 0);
    EXPECT_NEAR(g.cost, f.cost, 1e-9 * f.cost) << "the Jet flight's value is the double flight's";
    double norm = 0.0;
    for (double v : g.gradient) norm += v * v;
    norm = std::sqrt(norm);
    EXPECT_GT(norm, 0.0);
    std::printf("%s theta [%.2f %.2f %.2f %.2f %.2f] J %.6f (Jet pass %+.1e, saturation %.3g):", name, theta[0],
                theta[1], theta[2], theta[3], theta[4], f.cost, (g.cost - f.cost) / f.cost, f.terms.saturation);
    for (std::size_t j = 0; j < theta.size(); ++j) {
      std::vector<double> plus = theta, minus = theta;
      plus[j] += h;
      minus[j] -= h;
      const double fd = (cost.evaluate(plus, false).cost - cost.evaluate(minus, false).cost) / (2.0 * h);
      const double error = std::abs(g.gradient[j] - fd) / std::max(std::abs(g.gradient[j]), 1e-3 * norm);
      std::printf(" [%.6g vs fd %.6g: %.1e]", g.gradient[j], fd, error);
      worst = std::max(worst, error);
    }
    std::printf("\n");
  }
  std::printf("%s: worst relative gradient error %.2e\n", name, worst);
  return worst;
}

TEST(TuningCost, JetGradientMatchesCentralDifferencesWithSmoothSwitching) {
  EXPECT_LT(worst_gradient_error(SwitchingFunction::tanh, 1e-3, "tanh"), 1e-5);
}

TEST(TuningCost, JetGradientMatchesCentralDifferencesWithSatSwitching) {
  // sat(k / eps) and the exact sig(e_dot)^(2 - 1/a) have kinks: looser.
  EXPECT_LT(worst_gradient_error(SwitchingFunction::sat, 0.0, "sat"), 1e-3);
}

// ---- 3. a known optimum -------------------------------------------------------------------------

// Golden-section search for the minimum of f on [lo, hi], to `tolerance`.
double golden_section(const std::function<double(double)>& f, double lo, double hi, double tolerance) {
  const double r = (std::sqrt(5.0) - 1.0) / 2.0;
  double x1 = hi - r * (hi - lo), x2 = lo + r * (hi - lo), f1 = f(x1), f2 = f(x2);
  while (hi - lo > tolerance) {
    if (f1 < f2) {
      hi = x2;
      x2 = x1;
      f2 = f1;
      x1 = hi - r * (hi - lo);
      f1 = f(x1);
    } else {
      lo = x1;
      x1 = x2;
      f1 = f2;
      x2 = lo + r * (hi - lo);
      f2 = f(x2);
    }
  }
  return 0.5 * (lo + hi);
}

// Interior local minima of samples c (strictly below both neighbours; an end counts if below its one).
int local_minima(const std::vector<double>& c) {
  int count = 0;
  for (std::size_t i = 0; i < c.size(); ++i)
    if ((i == 0 || c[i] < c[i - 1]) && (i + 1 == c.size() || c[i] < c[i + 1])) ++count;
  return count;
}

TEST(Tuner, OptimizersFindTheScannedOptimumOfOneGain) {
  // beta of z on a log scale over [1, 200], every other gain fixed; z tracks sin t, the angles
  // hold 0; one training scenario of the paper (mass, inertia errors, bounded disturbance); 3 s.
  // Switching tanh with power smoothing 1e-3: the cost is then unimodal in beta even at a 1e-4
  // resolution (with sat and exact powers it has ~20 shallow kink minima within 0.04 of the
  // optimum, which no local method can be asked to resolve). Small beta tracks badly, beta near
  // 200 diverges; the optimum is interior, near beta = 21.
  json j = short_problem(json::array({gain("beta", {"z"}, 1, 200, true)}), 3.0, 1);
  j["reference"]["channels"] = {{"z", sine(1.0)}, {"roll", hold()}, {"pitch", hold()}, {"yaw", hold()}};
  TunableProblem tunable = load_tunable_problem(write_problem(j, "known_optimum"));
  Problem& problem = tunable.problem;
  problem.gain_set.structure.switching = SwitchingFunction::tanh;
  problem.gain_set.structure.power_smoothing = 1e-3;
  const TuningSpec& spec = tunable.tuning;
  const TuningCost cost(problem, spec, 1);
  auto J = [&](double theta) { return cost.evaluate({theta}, false).cost; };

  const int n = 200;
  std::vector<double> coarse(n + 1);
  for (int i = 0; i <= n; ++i) coarse[static_cast<std::size_t>(i)] = J(static_cast<double>(i) / n);
  const auto best = std::min_element(coarse.begin(), coarse.end()) - coarse.begin();
  ASSERT_EQ(local_minima(coarse), 1) << "not unimodal on the coarse grid";
  ASSERT_GT(best, 0);
  ASSERT_LT(best, n);
  const double lo = static_cast<double>(best - 1) / n, hi = static_cast<double>(best + 1) / n;
  std::vector<double> fine(101);
  for (int i = 0; i <= 100; ++i) fine[static_cast<std::size_t>(i)] = J(lo + (hi - lo) * i / 100.0);
  ASSERT_EQ(local_minima(fine), 1) << "not unimodal around the optimum at a resolution of " << (hi - lo) / 100.0;
  const double theta_star = golden_section(J, lo, hi, 1e-9);
  const double cost_star = J(theta_star);
  std::printf("scan: optimum theta %.8f (beta[z] = %.5f), J = %.12f; J(0) = %.4f, J(1) = %.4f, start theta %.4f\n",
              theta_star, spec.space.parameters[0].gain_value(theta_star), cost_star, coarse.front(), coarse.back(),
              cost.start()[0]);

  const std::vector<StageSpec> stages = {nlopt_stage("LN_BOBYQA", 200), nlopt_stage("GN_DIRECT_L", 200),
                                         nlopt_stage("GN_CRS2_LM", 200), ceres_stage(CeresJacobian::jet, 50),
                                         ceres_stage(CeresJacobian::numeric, 50)};
  for (const StageSpec& stage : stages) {
    const TuningResult r = run_pipeline(cost, {stage}, 7, nullptr);
    ASSERT_EQ(r.best_theta.size(), 1u);
    std::printf("  %-42s theta %.8f (%+.1e) J %.12f (%+.1e) in %zu evaluations: %s\n", stage.describe().c_str(),
                r.best_theta[0], r.best_theta[0] - theta_star, r.best.cost, (r.best.cost - cost_star) / cost_star,
                r.history.size(), r.stages[0].stop_reason.c_str());
    EXPECT_NEAR(r.best_theta[0], theta_star, 1e-4) << stage.describe();
    EXPECT_NEAR(r.best.cost, cost_star, 1e-6 * cost_star) << stage.describe();
  }
}

// An NLopt stage never flies more than its max_evaluations (NLopt's own maxeval lets some
// algorithms overrun it: a comparison's equal budget would not be equal). Two gains, 1 s flights.
TEST(Tuner, NloptStagesStayWithinTheirEvaluationBudget) {
  json j = short_problem(json::array({gain("beta", {"z"}, 1, 200, true), gain("Gamma", {"z"}, 1, 500, true)}), 1.0, 1);
  TunableProblem tunable = load_tunable_problem(write_problem(j, "budget"));
  const TuningCost cost(tunable.problem, tunable.tuning, 1);
  int at_budget = 0;
  for (const char* algorithm : {"GN_CRS2_LM", "LD_LBFGS", "LN_BOBYQA", "GN_DIRECT_L", "LN_NELDERMEAD"})
    for (long budget : {3L, 7L, 25L}) {
      const TuningResult r = run_pipeline(cost, {nlopt_stage(algorithm, budget)}, 5, nullptr);
      EXPECT_LE(r.stages[0].evaluations, budget) << algorithm << " " << r.stages[0].stop_reason;
      EXPECT_EQ(static_cast<long>(r.history.size()), 1 + r.stages[0].evaluations);  // the start, then the stage
      if (r.stages[0].evaluations == budget) {
        ++at_budget;
        EXPECT_EQ(r.stages[0].stop_reason, "MAXEVAL_REACHED") << algorithm << " " << budget;
      }
    }
  EXPECT_GE(at_budget, 10);  // most runs use the whole budget: the check above is exercised
}

// ---- 4. a diverging candidate -------------------------------------------------------------------

TEST(TuningCost, DivergingCandidateCostsAFiniteCrashPenalty) {
  // beta[roll,pitch] up to 1e4: the attitude loops chatter, diverge and tilt past the limit.
  const json space = json::array({gain("beta", {"roll", "pitch"}, 1, 1e4, true)});
  TunableProblem tunable = load_tunable_problem(write_problem(short_problem(space, 2.0, 1), "crash"));
  const Problem& problem = tunable.problem;
  const TuningSpec& spec = tunable.tuning;
  const TuningCost cost(problem, spec, 1);
  const double duration = 2.001;  // 2001 ticks of 1 ms
  for (double theta : {0.9, 1.0}) {
    const Evaluation e = cost.evaluate({theta}, false);
    const Evaluation g = cost.evaluate({theta}, true);
    const FlightCost<double> flight = cost.all_residuals(&theta, nullptr)[0];
    std::printf("beta[roll,pitch] = %.1f: J %.6g, crashed %d at %.3f s, crash term %.6f; with the gradient: J %.6g, "
                "crashed %d, dJ/dtheta %.3g\n",
                spec.space.parameters[0].gain_value(theta), e.cost, e.crashed, flight.crash_time_s, e.terms.crash,
                g.cost, g.crashed, g.gradient[0]);
    ASSERT_TRUE(std::isfinite(e.cost));
    EXPECT_GT(e.cost, spec.weights.crash);
    EXPECT_EQ(e.crashed, 1);
    ASSERT_TRUE(flight.crashed);
    EXPECT_LT(flight.crash_time_s, duration);
    // The penalty grows with the flight time lost: w_crash (1 + (T - t_crash) / T).
    EXPECT_NEAR(e.terms.crash, spec.weights.crash * (1.0 + (duration - flight.crash_time_s) / duration), 1e-9);
    ASSERT_TRUE(std::isfinite(g.cost));
    EXPECT_GT(g.cost, spec.weights.crash);
    EXPECT_EQ(g.crashed, 1);
    ASSERT_EQ(g.gradient.size(), 1u);
    EXPECT_TRUE(std::isfinite(g.gradient[0]));
  }
}

// ---- 5. reproducibility -------------------------------------------------------------------------

TEST(Tuner, SameSeedSameResultOnAnyThreadCount) {
  // The paper's own search space (12 gains: the 16-wide Jet), two training scenarios, 2 s flights;
  // GN_CRS2_LM (random, from the seed) for 40 evaluations, then 2 Ceres iterations.
  const json space = paper_json()["tuning"]["search_space"];
  TunableProblem tunable = load_tunable_problem(write_problem(short_problem(space, 2.0, 2), "reproducible"));
  const Problem& problem = tunable.problem;
  const TuningSpec& spec = tunable.tuning;
  const std::vector<StageSpec> stages = {nlopt_stage("GN_CRS2_LM", 40), ceres_stage(CeresJacobian::jet, 2)};
  const TuningCost one(problem, spec, 1), two(problem, spec, 2);
  ASSERT_EQ(two.threads(), 2);
  const TuningResult a = run_pipeline(one, stages, 11, nullptr);
  const TuningResult b = run_pipeline(one, stages, 11, nullptr);
  const TuningResult c = run_pipeline(two, stages, 11, nullptr);
  std::printf("J %.9f -> %.9f in %zu evaluations (threads 1), %.9f in %zu (again), %.9f in %zu (threads 2)\n",
              a.start.cost, a.best.cost, a.history.size(), b.best.cost, b.history.size(), c.best.cost,
              c.history.size());
  EXPECT_LT(a.best.cost, a.start.cost);
  EXPECT_EQ(a.best_theta, b.best_theta);
  EXPECT_EQ(a.best_theta, c.best_theta);
  EXPECT_EQ(a.best.cost, c.best.cost);
  ASSERT_EQ(a.history.size(), c.history.size());
  for (std::size_t i = 0; i < a.history.size(); ++i) {
    EXPECT_EQ(a.history[i].theta, c.history[i].theta) << "evaluation " << i + 1;
    EXPECT_EQ(a.history[i].cost, c.history[i].cost) << "evaluation " << i + 1;
  }
  const std::string bytes_one = gain_set_to_string(one.space().apply(problem.gain_set, a.best_theta));
  const std::string bytes_two = gain_set_to_string(two.space().apply(problem.gain_set, c.best_theta));
  EXPECT_EQ(bytes_one, bytes_two);
}

// ---- 6. strict loading of the search space --------------------------------------------------------

// load_problem must reject the edited paper problem with exactly "<file>: <expected>".
void expect_rejected(const std::string& name, const std::function<void(json&)>& edit, const std::string& expected) {
  json j = paper_json();
  edit(j["tuning"]);
  const std::string path = write_problem(j, "reject_" + name);
  try {
    load_problem(path);
    ADD_FAILURE() << name << ": accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), path + ": " + expected) << name;
  }
}

// The edit that makes the search space `entries` alone.
std::function<void(json&)> searching(const json& entries) {
  return [entries](json& tuning) { tuning["search_space"] = entries; };
}

TEST(TuningSpec, RejectsBadSearchSpacesAndAlgorithmsWithTheRule) {
  expect_rejected("unknown_gain", searching(json::array({gain("betta", {"z"}, 1, 10, true)})),
                  "/tuning/search_space/0/gain: \"betta\" is not a gain of nntsmc: one of beta, exponent, Gamma, "
                  "sigma, rho, lambda, boundary_layer, L0, kappa, Delta, dead_zone, L_min, L_max, c_min, c_max, w_max, "
                  "error_floor, rbf_width, rbf_scale_x, rbf_scale_v");
  expect_rejected("bounds_outside_range", searching(json::array({gain("exponent", {"z"}, 0.4, 0.9, false)})),
                  "/tuning/search_space/0/bounds: [0.4, 0.9] must lie within the range of exponent: must be in "
                  "(0.5, 1)");
  expect_rejected("log_from_zero", searching(json::array({gain("sigma", {"z"}, 0.0, 1.0, true)})),
                  "/tuning/search_space/0/scale: a log scale needs a positive lower bound");
  expect_rejected("start_outside", searching(json::array({gain("beta", {"z"}, 5, 20, true)})),
                  "/tuning/search_space/0/bounds: the starting gain set's beta[z] = 3 lies outside [5, 20]");
  expect_rejected("tied_unequal", searching(json::array({gain("beta", {"z", "roll"}, 1, 50, true)})),
                  "/tuning/search_space/0/channels: tied channels must start equal: the starting gain set has 3 and 8 "
                  "for beta");
  expect_rejected("searched_twice",
                  searching(json::array(
                      {gain("beta", {"roll", "pitch"}, 1, 50, true), gain("beta", {"pitch"}, 1, 50, true)})),
                  "/tuning/search_space/1/channels: beta[pitch] is searched twice");
  expect_rejected("gamma_unstable", searching(json::array({gain("Gamma", {"z"}, 1, 2500, true)})),
                  "/tuning/search_space/0/bounds: Gamma up to 2500 gives Gamma * dt * (1 + sigma) = 2.525 with the "
                  "starting sigma at the gain set's rate: must stay < 2");
  expect_rejected("outer_loop_in_attitude", searching(json::array({gain("kp", {"outer_loop"}, 0.1, 10, true)})),
                  "/tuning/search_space/0/channels: the outer loop exists in position mode only");
  expect_rejected("unknown_line_search", [](json& t) { t["optimizer"]["stages"][2]["line_search"] = "quadratc"; },
                  "/tuning/optimizer/stages/2/line_search: value \"quadratc\" is not allowed: did you mean "
                  "\"quadratic\"? must be one of \"cubic\", \"quadratic\", \"bisection\"");
  expect_rejected("unknown_algorithm", [](json& t) { t["optimizer"]["stages"][0]["algorithm"] = "GN_CRS3"; },
                  "/tuning/optimizer/stages/0/algorithm: \"GN_CRS3\" is not an NLopt algorithm name (for example "
                  "GN_CRS2_LM, LN_BOBYQA, LD_LBFGS)");
}

}  // namespace
}  // namespace quadtune

namespace quadtune {
namespace {

// ---- sensitivity at the optimum (tune/sensitivity.hpp) --------------------------------------------
// The gradient in ln(gain) from the Jet Jacobian against central differences of flown costs, the
// +-10 % changes against flights of their own, the quadratic model against its definition, and the
// least-determined direction as an eigenvector of H = J_u^T J_u.
TEST(Sensitivity, GradientInLogGainMatchesCentralDifferencesOfTheFlownCost) {
  const json space = json::array({gain("beta", {"z"}, 0.5, 20, true), gain("exponent", {"z", "roll", "pitch", "yaw"}, 0.55, 0.95, false),
                                   gain("Gamma", {"z", "roll", "pitch", "yaw"}, 1, 1000, true)});
  TunableProblem tunable = load_tunable_problem(write_problem(short_problem(space, 2.0, 2), "sensitivity"));
  const TuningCost cost(tunable.problem, tunable.tuning, 1);
  const std::vector<double> theta = {0.6, 0.4, 0.5};
  const Sensitivity s = sensitivity_at(cost, tunable.problem.gain_set, theta);
  const GainSet at = cost.space().apply(tunable.problem.gain_set, theta);
  ASSERT_EQ(s.gains.size(), 3u);
  EXPECT_EQ(s.cost, cost.evaluate_gains(at.gains).cost);
  const double h = 1e-6;  // in ln(gain), as the theta test above
  for (std::size_t j = 0; j < 3; ++j) {
    const SearchParameter& p = cost.space().parameters[j];
    auto flown = [&](double factor) {
      GainSet moved = at;
      for (int c : p.channel_indices) moved.gains.channel[static_cast<std::size_t>(c)](p.gain_index) *= factor;
      return cost.evaluate_gains(moved.gains).cost;
    };
    const double fd = (flown(std::exp(h)) - flown(std::exp(-h))) / (2.0 * h);
    // Measured: 3.6e-8 (beta), 2.0e-5 (the exponent: sig(e)^a is rough in a near e = 0), 4.2e-8 (Gamma).
    const double tolerance[3] = {1e-7, 5e-5, 1e-7};
    EXPECT_NEAR(s.gains[j].gradient, fd, tolerance[j] * std::abs(fd)) << p.label();
    EXPECT_DOUBLE_EQ(s.gains[j].flown_plus, flown(1.1) / s.cost - 1.0) << p.label();
    EXPECT_DOUBLE_EQ(s.gains[j].flown_minus, flown(0.9) / s.cost - 1.0) << p.label();
    const double du = std::log(1.1);
    EXPECT_DOUBLE_EQ(s.gains[j].predicted_plus,
                     (s.gains[j].gradient * du + 0.5 * s.gains[j].curvature * du * du) / s.cost);
  }
  // exponent 0.5 * 1.1 + ... stays inside (0.5, 1) here; at 0.95 the +10 % move is refused.
  const Sensitivity edge = sensitivity_at(cost, tunable.problem.gain_set, {0.6, 1.0, 0.5});
  EXPECT_FALSE(edge.gains[1].flown_plus_valid);
  EXPECT_NE(edge.gains[1].why_plus.find("outside the gain's range"), std::string::npos);
  // The least-determined direction is a unit eigenvector with the smallest relative eigenvalue.
  ASSERT_FALSE(s.weak.empty());
  double norm = 0.0;
  for (double v : s.weak.front().combination) norm += v * v;
  EXPECT_NEAR(norm, 1.0, 1e-12);
  EXPECT_EQ(s.weak.front().relative_eigenvalue, s.relative_eigenvalues.front());
  EXPECT_DOUBLE_EQ(s.relative_eigenvalues.back(), 1.0);
}

// Ceres' projected line search (docs/cost.md §5.2): with cubic interpolation every trial step asks
// for the Jacobian; with quadratic interpolation or bisection the trials are plain evaluations, so a
// stage takes one Jacobian at its start and one per accepted step, at most max_iterations + 1.
TEST(Tuner, CeresLineSearchWithoutSlopesTakesAJacobianOnlyPerAcceptedStep) {
  const json space = paper_json()["tuning"]["search_space"];
  json file = short_problem(space, 2.0, 1);
  file["tuning"]["optimizer"]["stages"][2]["line_search"] = "bisection";
  TunableProblem tunable = load_tunable_problem(write_problem(file, "line_search"));
  EXPECT_EQ(tunable.tuning.stages[2].line_search, CeresLineSearch::bisection);  // the file's key
  EXPECT_EQ(tunable.tuning.stages[1].line_search, CeresLineSearch::cubic);      // NLopt's: the default, unused
  const TuningCost cost(tunable.problem, tunable.tuning, 1);
  const int iterations = 3;
  for (CeresLineSearch line_search : {CeresLineSearch::cubic, CeresLineSearch::quadratic, CeresLineSearch::bisection}) {
    StageSpec stage = ceres_stage(CeresJacobian::jet, iterations);
    stage.line_search = line_search;
    const TuningResult r = run_pipeline(cost, {stage}, 3, nullptr);
    int jacobians = 0, plain = 0;
    for (const HistoryRow& row : r.history)
      if (row.stage == 1) (row.gradient ? jacobians : plain) += 1;
    std::printf("  %-58s %d Jacobians, %d plain evaluations, J %.9f -> %.9f\n", stage.describe().c_str(), jacobians,
                plain, r.start.cost, r.best.cost);
    EXPECT_LT(r.best.cost, r.start.cost) << stage.describe();
    if (line_search == CeresLineSearch::cubic) {
      EXPECT_GT(jacobians, iterations + 1) << "the cubic search's trials take Jacobians";
    } else {
      EXPECT_GE(jacobians, 1) << stage.describe();
      EXPECT_LE(jacobians, iterations + 1) << stage.describe();
      EXPECT_GE(plain, iterations) << stage.describe();  // a line-search trial at least, every step
    }
  }
}

// A Ceres stage with the Jet Jacobian holds the gains that start on a bound their gradient pushes
// against (docs/cost.md §5.2: the box's active constraints, where theta_j = 0 and dJ/dtheta_j > 0 or
// theta_j = 1 and dJ/dtheta_j < 0), and only those: four gains start on a bound, two pushed out of
// the box and two into it. The held ones keep their bound's exact value in every evaluation of the
// stage, the report names them, and the stage flies its starting point once.
TEST(Tuner, CeresHoldsTheGainsOnABoundTheirGradientPushesAgainst) {
  // Started at the gain set's values: beta[z] 3, rho[z] 5, Gamma 50, lambda 0.01.
  const json space = json::array({gain("beta", {"z"}, 3.0, 20.0, true), gain("rho", {"z"}, 0.1, 5.0, true),
                                  gain("Gamma", {"z", "roll", "pitch", "yaw"}, 1.0, 50.0, true),
                                  gain("lambda", {"z", "roll", "pitch", "yaw"}, 0.01, 0.1, true),
                                  gain("beta", {"roll", "pitch"}, 1.0, 50.0, true)});
  TunableProblem tunable = load_tunable_problem(write_problem(short_problem(space, 2.0, 1), "held_on_bounds"));
  const TuningCost cost(tunable.problem, tunable.tuning, 1);
  const std::vector<double> start = cost.start();
  const Evaluation at_start = cost.evaluate(start, true);
  std::vector<int> pushed_out, pushed_in;
  for (int j = 0; j < cost.dimension(); ++j) {
    const double x = start[static_cast<std::size_t>(j)], g = at_start.gradient[static_cast<std::size_t>(j)];
    if (x != 0.0 && x != 1.0) continue;
    const bool out = x == 0.0 ? g > 0.0 : g < 0.0;
    (out ? pushed_out : pushed_in).push_back(j);
    std::printf("  %-28s theta %g, dJ/dtheta %+.3e: %s\n", cost.space().parameters[static_cast<std::size_t>(j)].label().c_str(),
                x, g, out ? "pushed out of the box" : "pushed into it");
  }
  ASSERT_EQ(pushed_out.size() + pushed_in.size(), 4u);
  ASSERT_FALSE(pushed_out.empty());
  ASSERT_FALSE(pushed_in.empty());

  const TuningResult r = run_pipeline(cost, {ceres_stage(CeresJacobian::jet, 3)}, 3, nullptr);
  EXPECT_EQ(r.stages[0].held_on_bounds, pushed_out);
  EXPECT_LT(r.best.cost, r.start.cost);
  int rows = 0, at_start_rows = 0;
  for (const HistoryRow& row : r.history) {
    if (row.stage != 1) continue;
    ++rows;
    if (row.theta == start) ++at_start_rows;
    for (int j : pushed_out) EXPECT_EQ(row.theta[static_cast<std::size_t>(j)], start[static_cast<std::size_t>(j)]) << j;
  }
  EXPECT_GT(rows, 3);
  EXPECT_EQ(at_start_rows, 1);  // the Jacobian that decided what to hold is Ceres' iteration zero
  // A gain pushed into the box is free: the stage moves it.
  bool moved = false;
  for (int j : pushed_in) moved = moved || r.best_theta[static_cast<std::size_t>(j)] != start[static_cast<std::size_t>(j)];
  EXPECT_TRUE(moved);
}

// Every gain on a bound its gradient pushes against (the three of the test above): a KKT point of
// the box, where the stage flies its starting point only and says why it stopped.
TEST(Tuner, CeresWithEveryGainHeldStopsAtItsStart) {
  const json space = json::array({gain("rho", {"z"}, 0.1, 5.0, true),
                                  gain("Gamma", {"z", "roll", "pitch", "yaw"}, 1.0, 50.0, true),
                                  gain("lambda", {"z", "roll", "pitch", "yaw"}, 0.01, 0.1, true)});
  TunableProblem tunable = load_tunable_problem(write_problem(short_problem(space, 2.0, 1), "all_held"));
  const TuningCost cost(tunable.problem, tunable.tuning, 1);
  const TuningResult r = run_pipeline(cost, {ceres_stage(CeresJacobian::jet, 3)}, 3, nullptr);
  EXPECT_EQ(r.stages[0].held_on_bounds, (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(r.stages[0].stop_reason.rfind("ALL_ON_BOUNDS: ", 0), 0u) << r.stages[0].stop_reason;
  EXPECT_EQ(r.stages[0].evaluations, 1);
  EXPECT_EQ(r.best_theta, cost.start());
}

// Every NLopt name maps to its code, anything else to -1, never to an out-of-range nlopt_algorithm
// (NLopt's nlopt_algorithm_from_string returns -1 as the enum: the fuzzer's UBSan finding).
TEST(NloptNames, EveryAlgorithmNameMapsToItsCodeAndNothingElseDoes) {
  for (int code = 0; code < NLOPT_NUM_ALGORITHMS; ++code)
    EXPECT_EQ(nlopt_algorithm_code(nlopt_algorithm_to_string(static_cast<nlopt_algorithm>(code))), code);
  EXPECT_EQ(nlopt_algorithm_code("GN_CRS2_LM"), NLOPT_GN_CRS2_LM);
  EXPECT_EQ(nlopt_algorithm_code("LD_LBFGS"), NLOPT_LD_LBFGS);
  for (const char* name : {"GN_CRS1_LM", "", "gn_crs2_lm", "GN_CRS2_LM ", "LD_LBFGS\n"})
    EXPECT_EQ(nlopt_algorithm_code(name), -1) << name;
}

}  // namespace
}  // namespace quadtune
