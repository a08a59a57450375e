// The reverse-mode gradient (tune/adjoint_cost.hpp, tune/reverse_mode.hpp) against mathematics:
//   it equals the forward-mode Jet gradient sum_i r_i dr_i/dtheta (two exact derivatives of the
//   same flight but for its last bits: the Jets fly their own, the reverse mode replays segments
//   from the double flight's states), on flights that exercise every piece of state a
//   segment starts from (core/state_visitor.hpp): sensors with delay, noise and a random walk (one
//   sampled at 20 Hz, so its held value crosses segments' starts), a command delay, a motor fault,
//   saturated rotors, every controller type's law and both modes, and flights whose ticks do not
//   fill their last segment;
//   at 68 gains, beyond the switch to reverse mode, it agrees with central differences of the
//   flown cost;
//   its residuals are the double flight's, bit for bit; a crashed flight gives no gradient;
//   each elementary function's derivative agrees with a central difference;
//   the kernels recorded in fewer nodes (the RBF estimator's, the law's, the measurement's, the
//   mixer's, the RK4 step's, the rotation) have the generic code's values and derivatives, and the
//   RK4 slope the double plant's values and the generic code's derivatives;
//   beyond 16 gains the Jet Jacobian, taken in 16-column blocks, equals narrower Jets' columns.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "quadtune/core/strict_json.hpp"
#include "quadtune/io/airframe_file.hpp"
#include "quadtune/io/problem_file.hpp"
#include "quadtune/plant/rk4.hpp"
#include "quadtune/runtime/mixer.hpp"
#include "quadtune/runtime/nntsmc_law.hpp"
#include "quadtune/tune/adjoint_cost.hpp"
#include "quadtune/tune/jet_cost.hpp"
#include "quadtune/tune/reverse_mode.hpp"
#include "quadtune/tune/tuning_cost.hpp"
#include "test_support.hpp"

namespace quadtune {
namespace {

using nlohmann::json;

std::string write_problem(const json& j, const std::string& name) {
  return test::write_temp_file(name + ".json", j.dump(2));
}

json gain(const std::string& name, const std::vector<std::string>& channels, double lo, double hi) {
  return {{"gain", name}, {"channels", channels}, {"bounds", {lo, hi}}, {"scale", "log"}};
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
        space.push_back(gain(names[k], {c}, v / 2.0, v * 2.0));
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

// The paper problem flying `duration_s`, one training scenario with these extra disturbances, the
// cost normalised by that scenario's own starting flight (docs/cost.md §3): the nominal scenario
// flies without the sensors and faults under test.
TunableProblem problem_with(const json& space, double duration_s, const json& disturbances, const std::string& name) {
  json j = test::paper_problem_json();
  j["tuning"]["cost"].erase("normalisers_from");
  j["flight"]["duration_s"] = duration_s;
  j["tuning"]["training_scenarios"]["count"] = 1;
  for (const json& d : disturbances) j["tuning"]["training_scenarios"]["scenario"]["disturbances"].push_back(d);
  j["tuning"]["search_space"] = space;
  return load_tunable_problem(write_problem(j, name));
}

const json kFiveGains = json::array({gain("beta", {"z"}, 0.5, 20), gain("beta", {"roll", "pitch"}, 1, 50),
                                     gain("Gamma", {"z", "roll", "pitch", "yaw"}, 1, 1000),
                                     gain("boundary_layer", {"z"}, 0.005, 0.5),
                                     gain("lambda", {"z", "roll", "pitch", "yaw"}, 0.002, 0.1)});

// The worst difference of the reverse-mode gradient from the Jet one, per component relative to
// max(|g_j|, 1e-3 ||g||); infinite if a component is not finite. The reverse-mode gradient's
// residuals are the double flight's, bit for bit: its forward pass is that flight. Its derivatives
// are taken along replays in reverse::Var from that flight's states, which differ from it in the
// last bits (Eigen vectorises the double flight's sums, not the Var flight's, and an adaptive
// flight carries the last bits on), as the Jets' flight does.
double worst_difference_from_jets(const TunableProblem& t, const std::vector<double>& theta) {
  const TuningCost cost(t.problem, t.tuning, 1);
  const Scenario& scenario = cost.scenarios()[0];
  std::vector<double> jacobian, gradient;
  const FlightCost<double> jet = flight_cost_with_jacobian(cost.context(), scenario, cost.space(), theta.data(), jacobian);
  const FlightCost<double> reverse = flight_cost_with_gradient(cost.context(), scenario, cost.space(), theta.data(),
                                                               gradient, OperandCheck::every_segment);
  const FlightCost<double> plain =
      flight_cost<double>(cost.context(), scenario, cost.space().gains<double>(t.problem.gain_set.gains, theta.data()));
  EXPECT_FALSE(plain.crashed);
  EXPECT_EQ(reverse.residuals.size(), plain.residuals.size());
  for (std::size_t i = 0; i < plain.residuals.size(); ++i)
    EXPECT_EQ(std::bit_cast<std::uint64_t>(reverse.residuals[i]), std::bit_cast<std::uint64_t>(plain.residuals[i])) << i;
  std::printf("saturation term %.6g\n", plain.terms.saturation);
  EXPECT_EQ(reverse.terms.saturation, plain.terms.saturation);  // a count of ticks: the same bits
  const std::size_t n = theta.size();
  std::vector<double> expected(n, 0.0);
  for (std::size_t i = 0; i < jet.residuals.size(); ++i)
    for (std::size_t j = 0; j < n; ++j) expected[j] += jet.residuals[i] * jacobian[i * n + j];
  double norm = 0.0;
  for (double g : expected) norm += g * g;
  norm = std::sqrt(norm);
  EXPECT_GT(norm, 0.0);
  double worst = 0.0;
  for (std::size_t j = 0; j < n; ++j) {
    if (!std::isfinite(gradient[j])) return std::numeric_limits<double>::infinity();
    worst = std::max(worst, std::abs(gradient[j] - expected[j]) / std::max(std::abs(expected[j]), 1e-3 * norm));
  }
  return worst;
}

TEST(ReverseModeGradient, EqualsTheJetGradientOnTheDefaultProblem) {
  // problems/paper.json as shipped (12 tied gains, 10 s, 10 001 ticks: the last segment holds 17).
  const TunableProblem t = load_tunable_problem(test::source_path("problems/paper.json"));
  const TuningCost cost(t.problem, t.tuning, 1);
  const double worst = worst_difference_from_jets(t, cost.start());
  std::printf("default problem: worst relative difference from the Jet gradient %.2e\n", worst);
  EXPECT_LT(worst, 5e-6);  // measured 6.7e-7 (the smallest component, 0.2 % of the largest)
}

TEST(ReverseModeGradient, EqualsTheJetGradientThroughSensorsDelaysFaultsAndSaturation) {
  const json disturbances = json::array(
      {{{"type", "sensor"}, {"quantity", "attitude"}, {"noise_std", {1e-3, 1e-3, 1e-3}}, {"bias", {1e-3, 0.0, -1e-3}},
        {"sample_rate_hz", 20.0}, {"delay_ticks", 3}, {"random_walk_per_sqrt_s", {1e-3, 1e-3, 1e-3}}},
       {{"type", "sensor"}, {"quantity", "velocity"}, {"noise_std", {1e-2, 1e-2, 1e-2}}, {"bias", {0.0, 0.0, 0.0}},
        {"sample_rate_hz", 1000.0}, {"delay_ticks", 1}},
       {{"type", "command_delay"}, {"delay_ticks", 2}},
       {{"type", "motor_fault"}, {"motor", 2}, {"start_s", 0.7}, {"efficiency", 0.8}, {"ramp_s", 0.3}},
       // lifts the vehicle harder than its weight from 1.2 s: the rotors saturate at their minimum
       {{"type", "external_load"}, {"quantity", "force"}, {"frame", "world"}, {"amplitude", {0.0, 0.0, 60.0}},
        {"profile", "step"}, {"start_s", 1.0}}});
  const TunableProblem t = problem_with(kFiveGains, 1.5, disturbances, "disturbed");  // 1501 ticks: 29 in the last segment
  const double worst = worst_difference_from_jets(t, {0.3, 0.6, 0.5, 0.4, 0.45});
  std::printf("sensors, delays, a fault and saturation: worst relative difference from the Jet gradient %.2e\n", worst);
  EXPECT_LT(worst, 2e-8);  // measured 2.9e-9
}

// A shipped problem flying `duration_s` with one training scenario, searching `space` (its own if
// null), its files found in the source tree.
TunableProblem shipped_with(const std::string& problem, const std::string& gain_set, const json& space,
                            double duration_s) {
  json j = JsonReader::parse_file(test::source_path("problems/" + problem + ".json"));
  j["airframe"] = test::source_path("problems/" + j["airframe"].get<std::string>());
  j["gain_set"] = test::source_path("problems/gainsets/" + gain_set + ".json");
  j["flight"]["duration_s"] = duration_s;
  j["tuning"]["training_scenarios"]["count"] = 1;
  if (!space.is_null()) j["tuning"]["search_space"] = space;
  return load_tunable_problem(write_problem(j, problem + "_" + gain_set));
}

TEST(ReverseModeGradient, EqualsTheJetGradientForEveryControllerTypeAndMode) {
  // Every law's state, the outer loop's command filter and the se3 law's applied thrust cross the
  // segments' starts (core/state_visitor.hpp); 1.5 s: 47 segments, the last of 29 ticks.
  struct Case {
    std::string problem, gain_set;
    std::vector<std::string> gains;  // each searched per channel within [v / 2, 2 v]; none: the problem's own space
    double bound;                    // 10x the measured worst difference
  };
  const std::vector<Case> cases = {
      {"paper", "paper_smc", {"c", "K"}, 6e-13},
      {"paper", "paper_annc", {"c", "K", "Gamma", "sigma"}, 1.5e-12},
      {"paper", "paper_pid", {"kp", "kp_rate", "ki_rate"}, 7e-12},
      {"crazyflie2_circle", "crazyflie2_nntsmc", {}, 1.1e-10},  // position mode: the outer loop
      {"crazyflie2_circle_se3", "crazyflie2_se3", {}, 2e-13},
      // linear drag, wind gusts and motor lags through the RK4 slope's kernel (tune/reverse_mode.hpp)
      {"x500_figure_eight", "x500_nntsmc", {}, 4.5e-11},
  };
  for (const Case& c : cases) {
    json space;
    if (!c.gains.empty()) {
      const json set = JsonReader::parse_file(test::source_path("problems/gainsets/" + c.gain_set + ".json"));
      space = json::array();
      for (const std::string& g : c.gains)
        for (const char* channel : {"z", "roll", "pitch", "yaw"}) {
          const double v = set["channels"][channel][g].get<double>();
          space.push_back(gain(g, {channel}, v / 2.0, v * 2.0));
        }
    }
    const TunableProblem t = shipped_with(c.problem, c.gain_set, space, 1.5);
    const TuningCost cost(t.problem, t.tuning, 1);
    std::vector<double> theta = cost.start();
    for (std::size_t k = 0; k < theta.size(); ++k) theta[k] = std::clamp(theta[k] + 0.05 * std::sin(k + 1.0), 0.0, 1.0);
    const double worst = worst_difference_from_jets(t, theta);
    std::printf("%s with %s: worst relative difference from the Jet gradient %.2e\n", c.problem.c_str(),
                c.gain_set.c_str(), worst);
    EXPECT_LT(worst, c.bound) << c.gain_set;
  }
}

TEST(ReverseModeGradient, AtSixtyEightGainsMatchesCentralDifferences) {
  json problem = untied_gains(17, 2.0);
  problem["tuning"]["optimizer"]["stages"] = json::array({problem["tuning"]["optimizer"]["stages"][1]});  // LD_LBFGS
  TunableProblem t = load_tunable_problem(write_problem(problem, "sixtyeight"));
  t.problem.gain_set.structure.switching = SwitchingFunction::tanh;  // smooth: differences are exact to ~1e-7
  t.problem.gain_set.structure.power_smoothing = 1e-3;
  const TuningCost cost(t.problem, t.tuning, 1);
  ASSERT_EQ(cost.dimension(), 68);
  ASSERT_TRUE(cost.uses_reverse_mode());
  std::vector<double> theta = cost.start();
  for (std::size_t k = 0; k < theta.size(); ++k) theta[k] += 0.1 * std::sin(static_cast<double>(k));  // off the start
  const Evaluation g = cost.evaluate(theta, true);
  const Evaluation f = cost.evaluate(theta, false);
  EXPECT_EQ(f.crashed, 0);
  EXPECT_EQ(g.cost, f.cost);  // the gradient's forward pass is the plain flight
  double norm = 0.0;
  for (double v : g.gradient) norm += v * v;
  norm = std::sqrt(norm);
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
  // Measured 3.1e-6: the differences' own error, about 1e-8 in every component (the flight's cost
  // carries ~1e-14 of rounding, divided by 2h), relative to the floor 1e-3 |g|.
  EXPECT_LT(worst, 2e-5);
}

TEST(ReverseModeGradient, ACrashedFlightGivesNoGradient) {
  // A roll torque far beyond the rotors' authority tips the vehicle over within the flight.
  const json torque = json::array({{{"type", "external_load"}, {"quantity", "torque"}, {"frame", "body"},
                                    {"amplitude", {5.0, 0.0, 0.0}}, {"profile", "constant"}}});
  const TunableProblem t = problem_with(kFiveGains, 2.0, torque, "crash");
  const TuningCost cost(t.problem, t.tuning, 1);
  std::vector<double> theta = {0.3, 0.6, 0.5, 0.4, 0.45};
  std::vector<double> gradient;
  const FlightCost<double> plain =
      flight_cost<double>(cost.context(), cost.scenarios()[0], cost.space().gains<double>(t.problem.gain_set.gains, theta.data()));
  const FlightCost<double> reverse =
      flight_cost_with_gradient(cost.context(), cost.scenarios()[0], cost.space(), theta.data(), gradient);
  ASSERT_TRUE(plain.crashed) << "pick a theta that crashes";
  EXPECT_TRUE(reverse.crashed);
  EXPECT_EQ(reverse.crash_time_s, plain.crash_time_s);
  EXPECT_EQ(gradient, std::vector<double>(5, 0.0));
}

// Each elementary function of reverse::Var: the swept derivative against a central difference.
TEST(ReverseModeScalar, EachFunctionsDerivativeMatchesACentralDifference) {
  using reverse::Var;
  struct Case {
    const char* name;
    double x;
    Var (*f)(const Var&);
    double (*g)(double);
  };
  const Case cases[] = {
      {"sqrt", 1.7, [](const Var& v) { return sqrt(v); }, [](double v) { return std::sqrt(v); }},
      {"exp", 0.3, [](const Var& v) { return exp(v); }, [](double v) { return std::exp(v); }},
      {"log", 2.2, [](const Var& v) { return log(v); }, [](double v) { return std::log(v); }},
      {"sin", 0.9, [](const Var& v) { return sin(v); }, [](double v) { return std::sin(v); }},
      {"cos", 0.9, [](const Var& v) { return cos(v); }, [](double v) { return std::cos(v); }},
      {"tan", 0.4, [](const Var& v) { return tan(v); }, [](double v) { return std::tan(v); }},
      {"asin", 0.35, [](const Var& v) { return asin(v); }, [](double v) { return std::asin(v); }},
      {"tanh", 0.6, [](const Var& v) { return tanh(v); }, [](double v) { return std::tanh(v); }},
      {"atan2(x, 0.7)", 0.4, [](const Var& v) { return atan2(v, Var(0.7)); }, [](double v) { return std::atan2(v, 0.7); }},
      {"atan2(0.7, x)", 0.4, [](const Var& v) { return atan2(Var(0.7), v); }, [](double v) { return std::atan2(0.7, v); }},
      {"x * x / (1 - x)", 0.3, [](const Var& v) { return v * v / (1.0 - v); }, [](double v) { return v * v / (1.0 - v); }},
      {"2 / x - x / 3", 0.8, [](const Var& v) { return 2.0 / v - v / 3.0; }, [](double v) { return 2.0 / v - v / 3.0; }},
      {"-x + (x - 1) * 2", 0.8, [](const Var& v) { return -v + (v - 1.0) * 2.0; }, [](double v) { return -v + (v - 1.0) * 2.0; }},
      // x + c is x's own node: sums with a constant, as a double and as a constant Var
      {"(x + 2) (1.5 + x) (x - 0.5)", 0.7, [](const Var& v) { return (v + 2.0) * (1.5 + v) * (v - 0.5); },
       [](double v) { return (v + 2.0) * (1.5 + v) * (v - 0.5); }},
      {"(3 - x) (x + 1) - (x - 2) + (0.5 + x) x", 0.7,
       [](const Var& v) { return (Var(3.0) - v) * (v + Var(1.0)) - (v - Var(2.0)) + (Var(0.5) + v) * v; },
       [](double v) { return (3.0 - v) * (v + 1.0) - (v - 2.0) + (0.5 + v) * v; }},
  };
  for (const Case& c : cases) {
    reverse::Tape tape;
    Var x, y;
    {
      const reverse::ActiveTape recording(tape);
      x = Var::input(c.x);
      y = c.f(x);
    }
    EXPECT_EQ(y.a, c.g(c.x)) << c.name << ": the value is the double function's";
    std::vector<double> adjoint(tape.size() + 1, 0.0);  // by number: the tape's are 1 .. size
    adjoint[y.i] = 1.0;
    reverse::sweep(tape, adjoint.data());
    const double h = 1e-6, fd = (c.g(c.x + h) - c.g(c.x - h)) / (2.0 * h);
    EXPECT_NEAR(adjoint[x.i], fd, 1e-8 * std::max(1.0, std::abs(fd))) << c.name;
  }
}

// The swept adjoints of `inputs` for the output y (a tape numbered from 1).
std::vector<double> swept_adjoints(const reverse::Tape& tape, const reverse::Var& y, const std::vector<reverse::Var>& inputs) {
  std::vector<double> adjoint(tape.size() + 1, 0.0);
  adjoint[y.i] = 1.0;
  reverse::sweep(tape, adjoint.data());
  std::vector<double> out;
  for (const reverse::Var& x : inputs) out.push_back(adjoint[x.i]);
  return out;
}

// The reverse-mode kernels of the RBF estimator, the NN-TSMC law, the measurement, the mixer and
// the RK4 step (tune/reverse_mode.hpp) against the generic templates they stand in for (called
// qualified, with their template argument, so that no overload is found): each output has the
// generic code's bits and its swept derivatives the generic code's to rounding, in fewer nodes.
// Some operands are constants, as the constant neuron, a reference and an ideal motor's rotor state
// are in flight. A generic template that calls another kernel (the law's call sig(x)^p, the
// regressor's norm the squared norm) gets that kernel by argument-dependent lookup: each kernel is
// also tested here against its own generic code.
TEST(ReverseModeKernels, EstimatorAndRk4KernelsAreTheGenericCodeInFewerNodes) {
  using reverse::Var;
  struct Result {
    std::vector<double> values;
    std::vector<std::vector<double>> derivatives;  // of each output, in each input
    std::size_t nodes;
  };
  // outputs(inputs) flown on a fresh tape, fused (the overload) or generic.
  const auto fly = [](const std::vector<double>& at, const auto& f) {
    reverse::Tape tape;
    std::vector<Var> in, out;
    {
      const reverse::ActiveTape recording(tape);
      for (double a : at) in.push_back(Var::input(a));
      out = f(in);
    }
    Result r{{}, {}, tape.size()};
    for (const Var& y : out) {
      r.values.push_back(y.a);
      r.derivatives.push_back(y.i == 0 ? std::vector<double>(in.size(), 0.0) : swept_adjoints(tape, y, in));
    }
    return r;
  };
  const auto expect_same = [&](const std::vector<double>& at, const auto& fused, const auto& generic,
                               const std::string& what, bool fewer_nodes = true) {
    const Result f = fly(at, fused), g = fly(at, generic);
    ASSERT_EQ(f.values.size(), g.values.size()) << what;
    for (std::size_t o = 0; o < g.values.size(); ++o) {
      EXPECT_EQ(f.values[o], g.values[o]) << what << ", output " << o;
      for (std::size_t k = 0; k < at.size(); ++k)
        EXPECT_NEAR(f.derivatives[o][k], g.derivatives[o][k], 1e-14 * std::max(1.0, std::abs(g.derivatives[o][k])))
            << what << ", output " << o << ", input " << k;
    }
    std::printf("%s: %zu slots against %zu\n", what.c_str(), f.nodes - at.size(), g.nodes - at.size());
    if (fewer_nodes) EXPECT_LT(f.nodes, g.nodes) << what;
    else EXPECT_EQ(f.nodes, g.nodes) << what;
  };
  const auto values = [](int n, double scale, double phase) {
    std::vector<double> v;
    for (int k = 0; k < n; ++k) v.push_back(scale * std::sin(phase + 1.3 * k));
    return v;
  };
  const auto join = [](std::vector<std::vector<double>> parts) {
    std::vector<double> all;
    for (const auto& p : parts) all.insert(all.end(), p.begin(), p.end());
    return all;
  };
  // Ten neurons from in[first ..]; entry 0 the constant `constant` instead when given.
  const auto neurons = [](const std::vector<Var>& in, std::size_t first, std::optional<double> constant = {}) {
    NeuronVector<Var> v(10);
    for (Eigen::Index k = 0; k < 10; ++k) v(k) = in[first + static_cast<std::size_t>(k)];
    if (constant) v(0) = Var(*constant);
    return v;
  };
  const auto entries = [](const auto& v) { return std::vector<Var>(v.data(), v.data() + v.size()); };

  // x, v, s = 1 / (2 width^2), scale_x, scale_v; grids with and without the constant neuron, one of
  // a single centre, and one whose rate is a constant
  for (const auto& grid : {std::tuple{3, 3, true, false}, std::tuple{2, 4, false, false}, std::tuple{1, 1, true, false},
                           std::tuple{3, 2, true, true}}) {
    const auto [grid_x, grid_v, constant_neuron, v_constant_] = grid;
    const bool v_constant = v_constant_;
    ControllerStructure structure;
    structure.rbf_grid_x = grid_x;
    structure.rbf_grid_v = grid_v;
    structure.constant_neuron = constant_neuron;
    const auto basis = [&](bool fused) {
      return [&, fused](const std::vector<Var>& in) {
        NeuronVector<Var> phi(neuron_count(structure));
        const Var v = v_constant ? Var(-1.1) : in[1];
        if (fused) rbf_basis(structure, in[0], v, in[2], in[3], in[4], phi);
        else quadtune::rbf_basis<Var>(structure, in[0], v, in[2], in[3], in[4], phi);
        return entries(phi);
      };
    };
    expect_same({0.6, -1.1, 2.0, 1.7, 1.9}, basis(true), basis(false),
                "RBF basis " + std::to_string(grid_x) + " x " + std::to_string(grid_v) + (v_constant ? ", v constant" : ""));
  }
  for (const double smoothing : {0.0, 0.05})
    for (const double x : {0.37, -0.37, 0.0}) {
      if (x == 0.0 && smoothing == 0.0) continue;  // 0 x: one node either way
      const std::string what = "signed power of " + std::to_string(x) + ", smoothing " + std::to_string(smoothing);
      expect_same(
          {x, 0.6}, [&](const std::vector<Var>& in) { return std::vector<Var>{signed_power(in[0], in[1], smoothing)}; },
          [&](const std::vector<Var>& in) {
            return std::vector<Var>{quadtune::signed_power<Var>(in[0], in[1], smoothing)};
          },
          what);
    }
  for (std::optional<double> constant : {std::optional<double>{}, std::optional<double>{1.0}}) {
    const std::string which = constant ? " with a constant entry" : "";
    expect_same(
        values(10, 0.3, 1.0), [&](const std::vector<Var>& in) { return std::vector<Var>{squared_norm(neurons(in, 0, constant))}; },
        [&](const std::vector<Var>& in) { return std::vector<Var>{quadtune::squared_norm<Var>(neurons(in, 0, constant))}; },
        "squared norm" + which);
    const std::vector<double> ab = join({values(10, 0.3, 1.0), values(10, 0.8, 0.2)});
    expect_same(
        ab, [&](const std::vector<Var>& in) { return std::vector<Var>{neuron_dot(neurons(in, 0), neurons(in, 10, constant))}; },
        [&](const std::vector<Var>& in) {
          return std::vector<Var>{quadtune::neuron_dot<Var>(neurons(in, 0), neurons(in, 10, constant))};
        },
        "dot product" + which);
    // alpha, beta, then y and x
    const std::vector<double> filter = join({{0.93, 0.07}, values(10, 0.6, 0.4), values(10, 0.5, 2.0)});
    expect_same(
        filter,
        [&](const std::vector<Var>& in) {
          NeuronVector<Var> y = neurons(in, 2);
          low_pass(y, in[0], in[1], neurons(in, 12, constant));
          std::vector<Var> out = entries(y);
          out.push_back(low_pass(in[2], in[0], in[1], constant ? Var(*constant) : in[12]));
          return out;
        },
        [&](const std::vector<Var>& in) {
          NeuronVector<Var> y = neurons(in, 2);
          quadtune::low_pass<Var>(y, in[0], in[1], neurons(in, 12, constant));
          std::vector<Var> out = entries(y);
          out.push_back(quadtune::low_pass<Var>(in[2], in[0], in[1], constant ? Var(*constant) : in[12]));
          return out;
        },
        "low pass" + which);
    // step, e, sigma, then w, phi_f and w_target (constant but for its first entry, or all constant)
    const std::vector<double> weights = join({{2e-3, -0.7, 0.05}, values(10, 0.4, 0.1), values(10, 0.9, 1.5), {0.25}});
    const auto target = [&](const std::vector<Var>& in) {
      NeuronVector<Var> t = NeuronVector<Var>::Constant(10, Var(0.0));
      t(0) = constant ? Var(*constant) : in[23];
      return t;
    };
    expect_same(
        weights,
        [&](const std::vector<Var>& in) {
          NeuronVector<Var> w = neurons(in, 3);
          weight_step(w, in[0], neurons(in, 13), in[1], in[2], target(in));
          return entries(w);
        },
        [&](const std::vector<Var>& in) {
          NeuronVector<Var> w = neurons(in, 3);
          quadtune::weight_step<Var>(w, in[0], neurons(in, 13), in[1], in[2], target(in));
          return entries(w);
        },
        "weight step" + which);
    // delta, x_ddot_f, then phi_f
    expect_same(
        join({{0.1, -0.8}, values(10, 0.6, 0.4)}),
        [&](const std::vector<Var>& in) { return std::vector<Var>{regressor_norm(in[0], in[1], neurons(in, 2, constant))}; },
        [&](const std::vector<Var>& in) {
          return std::vector<Var>{quadtune::regressor_norm<Var>(in[0], in[1], neurons(in, 2, constant))};
        },
        "regressor norm" + which);
    expect_same(
        values(10, 0.4, 0.1), [&](const std::vector<Var>& in) { return std::vector<Var>{weight_norm(neurons(in, 0, constant))}; },
        [&](const std::vector<Var>& in) { return std::vector<Var>{quadtune::weight_norm<Var>(neurons(in, 0, constant))}; },
        "weight norm" + which);
    // w_max, then w: inside the ball (the squared norm unrecorded) and outside (the generic code)
    for (const double w_max : {3.0, 0.5}) {
      const bool projects = w_max < 1.0;
      expect_same(
          join({{w_max}, values(10, 0.4, 0.1)}),
          [&](const std::vector<Var>& in) {
            NeuronVector<Var> w = neurons(in, 1, constant);
            project_norm(w, in[0]);
            return entries(w);
          },
          [&](const std::vector<Var>& in) {
            NeuronVector<Var> w = neurons(in, 1, constant);
            quadtune::project_norm<Var>(w, in[0]);
            return entries(w);
          },
          "projection onto " + std::to_string(w_max) + which, !projects);
    }
    // c, step, x_ddot_f, e_u, m_n, sigma, c_target (the last a constant, or active)
    expect_same(
        {1.7, 2e-3, -0.8, 0.45, 1.3, 0.05, 1.5},
        [&](const std::vector<Var>& in) {
          return std::vector<Var>{estimate_step(in[0], in[1], in[2], in[3], in[4], in[5], constant ? Var(*constant) : in[6])};
        },
        [&](const std::vector<Var>& in) {
          return std::vector<Var>{
              quadtune::estimate_step<Var>(in[0], in[1], in[2], in[3], in[4], in[5], constant ? Var(*constant) : in[6])};
        },
        "estimate step" + which);
    // L, rho, k (a constant: in the dead zone, or active), kappa, L0
    expect_same(
        {0.8, 3.0, 0.35, 0.2, 0.5},
        [&](const std::vector<Var>& in) {
          return std::vector<Var>{leaky_gain_step(in[0], 1e-3, in[1], constant ? Var(0.0) : in[2], in[3], in[4])};
        },
        [&](const std::vector<Var>& in) {
          return std::vector<Var>{quadtune::leaky_gain_step<Var>(in[0], 1e-3, in[1], constant ? Var(0.0) : in[2], in[3], in[4])};
        },
        "leaky gain step" + which);
  }
  for (const bool last_constant : {false, true})
    expect_same(
        {0.31, 0.29},
        [&](const std::vector<Var>& in) {
          return std::vector<Var>{difference_quotient(in[0], last_constant ? Var(0.29) : in[1], 1e-3)};
        },
        [&](const std::vector<Var>& in) {
          return std::vector<Var>{quadtune::difference_quotient<Var>(in[0], last_constant ? Var(0.29) : in[1], 1e-3)};
        },
        std::string("difference quotient") + (last_constant ? " of a constant" : ""), !last_constant);
  // q, then w: a quaternion off the unit sphere, one whose pitch sine is clamped (s = 1.28), and one
  // with a constant rate
  for (const auto& [q, w_constant] : {std::pair{std::vector<double>{0.9, 0.2, -0.3, 0.25}, false},
                                      std::pair{std::vector<double>{0.8, 0.0, 0.8, 0.0}, false},
                                      std::pair{std::vector<double>{0.7, -0.4, 0.1, 0.5}, true}}) {
    const bool constant_rate = w_constant;
    const auto attitude = [&](bool fused) {
      return [fused, constant_rate](const std::vector<Var>& in) {
        const Vec4<Var> qv(in[0], in[1], in[2], in[3]);
        const Vec3<Var> wv(in[4], constant_rate ? Var(-0.3) : in[5], in[6]);
        Vec3<Var> euler, rate;
        if (fused) euler_attitude(qv, wv, euler, rate);
        else quadtune::euler_attitude<Var>(qv, wv, euler, rate);
        return std::vector<Var>{euler(0), euler(1), euler(2), rate(0), rate(1), rate(2)};
      };
    };
    expect_same(join({q, {0.4, -0.7, 1.1}}), attitude(true), attitude(false),
                "Euler attitude of (" + std::to_string(q[0]) + ", " + std::to_string(q[1]) + ", " + std::to_string(q[2]) +
                    ", " + std::to_string(q[3]) + ")" + (constant_rate ? ", a constant rate" : ""));
  }
  // The ntsm surface and equivalent control, both signs of e_dot, exact and smoothed powers: e,
  // e_dot, 1/a, beta, then c_hat, beta a, 2 - 1/a (x_d_ddot a constant, as a reference's is)
  for (const double smoothing : {0.0, 0.05})
    for (const double e_dot : {0.42, -0.42}) {
      const auto control = [&](bool fused) {
        return [fused, smoothing](const std::vector<Var>& in) {
          const Var ref_accel(-0.8);
          if (fused)
            return std::vector<Var>{ntsm_surface(in[0], in[1], in[2], in[3], smoothing),
                                    ntsm_equivalent_control(in[4], ref_accel, in[5], in[1], in[6], smoothing)};
          return std::vector<Var>{quadtune::ntsm_surface<Var>(in[0], in[1], in[2], in[3], smoothing),
                                  quadtune::ntsm_equivalent_control<Var>(in[4], ref_accel, in[5], in[1], in[6], smoothing)};
        };
      };
      expect_same({0.3, e_dot, 1.0 / 1.4, 2.5, 1.6, 3.5, 2.0 - 1.0 / 1.4}, control(true), control(false),
                  "ntsm surface and control, e_dot " + std::to_string(e_dot) + ", smoothing " + std::to_string(smoothing));
    }
  // u_eq - L S(k): u_eq, L, k, boundary layer; inside and beyond sat's layer, tanh, sign
  for (const auto& [kind, k] : {std::pair{SwitchingFunction::sat, 0.03}, std::pair{SwitchingFunction::sat, -0.3},
                                std::pair{SwitchingFunction::tanh, 0.03}, std::pair{SwitchingFunction::sign, 0.03}}) {
    const SwitchingFunction function = kind;
    expect_same(
        {1.2, 0.7, k, 0.05},
        [function](const std::vector<Var>& in) { return std::vector<Var>{switched_input(in[0], in[1], function, in[2], in[3])}; },
        [function](const std::vector<Var>& in) {
          return std::vector<Var>{quadtune::switched_input<Var>(in[0], in[1], function, in[2], in[3])};
        },
        std::string("switched input, ") + to_string(function) + " of " + std::to_string(k));
  }
  // the mixer's M x, one entry of x constant (a clipped rotor) or none
  Eigen::Matrix4d mixing;
  mixing << 0.25, -1.5, 1.5, 7.0, 0.25, 1.5, -1.5, 7.0, 0.25, 1.5, 1.5, -7.0, 0.25, -1.5, -1.5, -7.0;
  for (const bool clipped : {false, true}) {
    const auto product = [&](bool fused) {
      return [&, fused](const std::vector<Var>& in) {
        const Vec4<Var> x(in[0], clipped ? Var(40.0) : in[1], in[2], in[3]);
        return entries(fused ? constant_product(mixing, x) : quadtune::constant_product<Var>(mixing, x));
      };
    };
    expect_same({12.0, -0.3, 0.2, 0.05}, product(true), product(false),
                std::string("constant product") + (clipped ? ", an entry constant" : ""));
  }
  // x, k1 .. k4 of the RK4 step; the last four entries of each k constant (ideal motors)
  const std::vector<double> stages = join({values(kStateSize, 1.2, 0.3), values(kStateSize, 0.7, 1.1),
                                           values(kStateSize, 0.5, 2.3), values(kStateSize, 0.9, 0.8),
                                           values(kStateSize, 0.4, 1.9)});
  const auto state = [](const std::vector<Var>& in, int which) {
    PlantState<Var> v;
    for (int j = 0; j < kStateSize; ++j) v(j) = in[static_cast<std::size_t>(which * kStateSize + j)];
    if (which > 0) v.tail<4>().setConstant(Var(0.0));
    return v;
  };
  const double h = 1e-3;
  expect_same(
      stages, [&](const std::vector<Var>& in) { return entries(rk4_stage(state(in, 0), state(in, 1), 0.5 * h)); },
      [&](const std::vector<Var>& in) { return entries(quadtune::rk4_stage<Var>(state(in, 0), state(in, 1), 0.5 * h)); },
      "RK4 stage");
  expect_same(
      stages,
      [&](const std::vector<Var>& in) {
        PlantState<Var> x = state(in, 0);
        rk4_combine(x, state(in, 1), state(in, 2), state(in, 3), state(in, 4), h);
        return entries(x);
      },
      [&](const std::vector<Var>& in) {
        PlantState<Var> x = state(in, 0);
        quadtune::rk4_combine<Var>(x, state(in, 1), state(in, 2), state(in, 3), state(in, 4), h);
        return entries(x);
      },
      "RK4 combination");
}

// The rotation's reverse-mode specialisation (tune/reverse_mode.hpp): each entry the double
// rotation's bits, its swept derivative in each quaternion component the central difference of the
// double rotation (exact to rounding: the entries are quadratic in q).
TEST(ReverseModeKernels, RotationIsTheDoubleRotationWithItsDerivatives) {
  using reverse::Var;
  const Eigen::Vector4d q0 = Eigen::Vector4d(0.9, 0.2, -0.3, 0.25).normalized();
  const Eigen::Matrix3d R0 = rotation_WB<double>(q0);
  const double h = 1e-6;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      reverse::Tape tape;
      std::vector<Var> in;
      Var y;
      {
        const reverse::ActiveTape recording(tape);
        Vec4<Var> q;
        for (int k = 0; k < 4; ++k) {
          in.push_back(Var::input(q0(k)));
          q(k) = in.back();
        }
        y = rotation_WB<Var>(q)(i, j);
      }
      EXPECT_EQ(y.a, R0(i, j)) << i << j;
      const std::vector<double> d = swept_adjoints(tape, y, in);
      for (int k = 0; k < 4; ++k) {
        Eigen::Vector4d plus = q0, minus = q0;
        plus(k) += h;
        minus(k) -= h;
        const double fd = (rotation_WB<double>(plus)(i, j) - rotation_WB<double>(minus)(i, j)) / (2.0 * h);
        EXPECT_NEAR(d[static_cast<std::size_t>(k)], fd, 1e-9) << "R(" << i << ", " << j << ") in q" << k;
      }
    }
}

// The reverse-mode slope of the RK4 stages (tune/reverse_mode.hpp): its values are the double
// plant's bits, its swept derivatives in each state entry and rotor command the generic
// plant_derivative<Var>'s to rounding and central differences of the double plant's, in fewer
// nodes: with motor lags and ideal motors, linear drag, a weak motor, a wind, an external force
// and torque, commands above and below the rotor speed limits, and a quaternion off the unit sphere
// (as a stage's is). With the rotor aerodynamics on it is the generic code.
TEST(ReverseModeKernels, Rk4SlopeIsTheDoublePlantsWithTheGenericDerivatives) {
  using reverse::Var;
  const PlantModel paper = PlantModel::from_airframe(load_airframe(test::source_path("problems/airframes/paper.json")));
  PlantModel lagged = paper;
  lagged.motor_time_constants_s = Eigen::Vector4d(0.02, 0.03, 0.02, 0.025);
  lagged.drag_coefficient_B_Nspm = Eigen::Vector3d(0.1, 0.15, 0.3);
  lagged.motor_efficiency(2) = 0.7;
  PlantModel ideal = lagged;
  ideal.motor_time_constants_s.setZero();
  PlantModel aerodynamic = lagged;
  aerodynamic.aerodynamics.rotor_drag_kg_per_rad = 8e-5;
  aerodynamic.aerodynamics.translational_lift_kg_per_m = 1e-3;

  const double hover = paper.hover_rotor_speed_radps();
  PlantState<double> x0;
  x0 << 1.0, 2.0, 3.0, 0.5, -0.3, 0.2, 0.0, 0.0, 0.0, 0.0, 0.3, -0.5, 0.8, 0.9 * hover, 1.1 * hover, hover, 0.95 * hover;
  x0.segment<4>(state_index::q) = 1.01 * Eigen::Vector4d(0.9, 0.1, -0.2, 0.3).normalized();
  const Eigen::Vector4d cmd0(1.05 * hover, 2.0 * paper.rotor_speed_max_radps, paper.rotor_speed_min_radps - 0.1 * hover, 0.9 * hover);
  PlantInput<double> u0;
  u0.rotor_speed_cmd_radps = cmd0;
  u0.wind_W_mps = Eigen::Vector3d(1.0, -0.5, 0.2);
  u0.force_ext_W_N = Eigen::Vector3d(0.1, 0.0, -0.2);
  u0.torque_ext_B_Nm = Eigen::Vector3d(0.01, 0.0, -0.02);
  ASSERT_GT(cmd0(1), paper.rotor_speed_max_radps);
  ASSERT_LT(cmd0(2), paper.rotor_speed_min_radps);

  struct Result {
    PlantState<double> values;
    std::vector<std::vector<double>> derivatives;  // of each entry, in the 17 state entries and 4 commands
    std::size_t nodes;
  };
  const auto fly = [&](const PlantModel& model, bool fused) {
    reverse::Tape tape;
    std::vector<Var> in;
    PlantState<Var> dx;
    {
      const reverse::ActiveTape recording(tape);
      PlantState<Var> x;
      PlantInput<Var> u;
      for (int j = 0; j < kStateSize; ++j) in.push_back(x(j) = Var::input(x0(j)));
      for (int i = 0; i < 4; ++i) in.push_back(u.rotor_speed_cmd_radps(i) = Var::input(cmd0(i)));
      u.wind_W_mps = u0.wind_W_mps.cast<Var>();
      u.force_ext_W_N = u0.force_ext_W_N.cast<Var>();
      u.torque_ext_B_Nm = u0.torque_ext_B_Nm.cast<Var>();
      dx = fused ? rk4_slope(model, x, u) : quadtune::plant_derivative<Var>(model, x, u);
    }
    Result r{PlantState<double>(), {}, tape.size()};
    for (int j = 0; j < kStateSize; ++j) {
      r.values(j) = dx(j).a;
      r.derivatives.push_back(dx(j).i == 0 ? std::vector<double>(in.size(), 0.0) : swept_adjoints(tape, dx(j), in));
    }
    return r;
  };
  for (const auto& [name, model] : {std::pair<std::string, const PlantModel*>{"motor lags", &lagged},
                                    std::pair<std::string, const PlantModel*>{"ideal motors", &ideal}}) {
    const Result fused = fly(*model, true), generic = fly(*model, false);
    const PlantState<double> plain = plant_derivative<double>(*model, x0, u0);
    double worst_generic = 0.0, worst_fd = 0.0;
    for (int j = 0; j < kStateSize; ++j) {
      EXPECT_EQ(std::bit_cast<std::uint64_t>(fused.values(j)), std::bit_cast<std::uint64_t>(plain(j))) << name << " " << j;
      for (std::size_t k = 0; k < 21; ++k) {
        const double g = generic.derivatives[static_cast<std::size_t>(j)][k], d = fused.derivatives[static_cast<std::size_t>(j)][k];
        worst_generic = std::max(worst_generic, std::abs(d - g) / std::max(1.0, std::abs(g)));
        // central differences of the double plant in state entry or command k
        PlantState<double> xp = x0, xm = x0;
        PlantInput<double> up = u0, um = u0;
        const double h = 1e-6 * std::max(1.0, k < 17 ? std::abs(x0(static_cast<int>(k))) : std::abs(cmd0(static_cast<int>(k) - 17)));
        if (k < 17) {
          xp(static_cast<int>(k)) += h;
          xm(static_cast<int>(k)) -= h;
        } else {
          up.rotor_speed_cmd_radps(static_cast<int>(k) - 17) += h;
          um.rotor_speed_cmd_radps(static_cast<int>(k) - 17) -= h;
        }
        const double fd = (plant_derivative<double>(*model, xp, up)(j) - plant_derivative<double>(*model, xm, um)(j)) / (2.0 * h);
        worst_fd = std::max(worst_fd, std::abs(d - fd) / std::max(1.0, std::abs(fd)));
      }
    }
    std::printf("%s: worst relative difference from the generic derivatives %.2e, from central differences %.2e; %zu nodes against %zu\n",
                name.c_str(), worst_generic, worst_fd, fused.nodes, generic.nodes);
    EXPECT_LT(worst_generic, 2e-15) << name;  // measured 2.2e-16
    EXPECT_LT(worst_fd, 5e-9) << name;        // measured 5.8e-10
    EXPECT_LT(fused.nodes, generic.nodes / 2) << name;
  }
  const Result fused = fly(aerodynamic, true), generic = fly(aerodynamic, false);
  EXPECT_EQ(fused.nodes, generic.nodes);
  for (int j = 0; j < kStateSize; ++j) {
    EXPECT_EQ(fused.values(j), generic.values(j)) << "aerodynamics " << j;
    EXPECT_EQ(fused.derivatives[static_cast<std::size_t>(j)], generic.derivatives[static_cast<std::size_t>(j)]) << "aerodynamics " << j;
  }
}

// More than 16 gains: the Jet Jacobian (Ceres, the sensitivity report, the gradient up to
// kReverseModeAboveGains), taken in 16-column blocks and a narrower last one, equals narrower
// Jets' columns bit for bit: 44 gains, blocks 0-15, 16-31 and 32-43 (a 12-wide Jet).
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

}  // namespace
}  // namespace quadtune
