// Disturbance sets and disturbance kinds, tested against their definitions (docs/formats.md §4,
// docs/plant.md §2): counter-based seeding makes scenario k a function of the set and k alone;
// strict loading names the file and the JSON path.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <thread>

#include "quadtune/core/strict_json.hpp"
#include "quadtune/io/disturbance_set.hpp"
#include "quadtune/io/scenario_json.hpp"
#include "quadtune/io/problem_file.hpp"
#include "quadtune/plant/rk4.hpp"
#include "quadtune/sim/closed_loop.hpp"
#include "quadtune/sim/distribution.hpp"
#include "quadtune/sim/distribution.hpp"
#include "quadtune/runtime/flatness.hpp"
#include "quadtune/sim/sensors.hpp"
#include "quadtune/sim/simulation.hpp"
#include "test_support.hpp"

namespace quadtune {
namespace {

using nlohmann::json;

json set_json() {
  json tmpl = {{"name", "gen"},
               {"mass_error", 0.1},
               {"inertia_error", 0.1},
               {"disturbances", {{{"type", "bounded_channel"}, {"bound", {0.5, 0.5, 0.5, 0.5}}, {"frequency_radps", {0.5, 3.0}}}}}};
  json params = {
      {{"path", "/mass_error"}, {"distribution", {{"type", "uniform"}, {"low", 0.0}, {"high", 0.2}}}},
      {{"path", "/disturbances/0/bound/0"},
       {"distribution", {{"type", "truncated_normal"}, {"mean", 0.3}, {"std", 0.2}, {"low", 0.0}, {"high", 0.6}}}},
      {{"path", "/disturbances/0/bound/1"}, {"distribution", {{"type", "normal"}, {"mean", 5.0}, {"std", 0.1}}}},
      {{"path", "/disturbances/0/bound/2"}, {"distribution", {{"type", "fixed"}, {"value", 0.25}}}},
      {{"path", "/disturbances/0/frequency_radps"}, {"distribution", {{"type", "choice"}, {"values", {{0.5, 1.0}, {1.0, 4.0}}}}}}};
  return {{"format", "quadtune.disturbance_set"},
          {"version", 1},
          {"name", "test"},
          {"description", "a test set"},
          {"entries",
           {{{"type", "scenario"},
             {"scenario", {{"name", "fixed"}, {"seed", 3}, {"mass_error", 0.0}, {"inertia_error", 0.0}, {"disturbances", json::array()}}}},
            {{"type", "monte_carlo"}, {"seed", 77}, {"count", 40}, {"template", tmpl}, {"parameters", params}}}}};
}

std::string write_temp(const json& j, const std::string& name) {
  return test::write_temp_file(name + ".json", j.dump(2));
}

// The record (less the file name) and the realised scenario's drawn values.
std::string drawn_text(const DisturbanceSet& set, int k) {
  DrawnScenario d = set.draw(k);
  d.record.erase("file");
  return d.record.dump() + scenario_to_json(d.scenario).dump();
}

TEST(DisturbanceSet, ScenarioKIsTheSameWhateverTheOrderAndThread) {
  const DisturbanceSet set = load_disturbance_set(write_temp(set_json(), "order"));
  ASSERT_EQ(set.size(), 41);
  std::vector<std::string> forward, backward(41), threaded(41);
  for (int k = 0; k < 41; ++k) forward.push_back(drawn_text(set, k));
  for (int k = 40; k >= 0; --k) backward[static_cast<std::size_t>(k)] = drawn_text(set, k);
  std::thread a([&] { for (int k = 0; k < 41; k += 2) threaded[static_cast<std::size_t>(k)] = drawn_text(set, k); });
  std::thread b([&] { for (int k = 39; k >= 1; k -= 2) threaded[static_cast<std::size_t>(k)] = drawn_text(set, k); });
  a.join();
  b.join();
  EXPECT_EQ(forward, backward);
  EXPECT_EQ(forward, threaded);
  // A set loaded again (or scenario k alone, first) gives the same scenario.
  const DisturbanceSet again = load_disturbance_set(write_temp(set_json(), "order2"));
  EXPECT_EQ(drawn_text(again, 17), forward[17]);
  // Different samples differ, and the record names what was drawn.
  EXPECT_NE(forward[1], forward[2]);
  const DrawnScenario d = set.draw(5);
  EXPECT_EQ(d.record["index"], 5);
  EXPECT_EQ(d.record["entry"], 1);
  EXPECT_EQ(d.record["sample"], 4);
  EXPECT_EQ(d.scenario.seed(), splitmix64(77 + 4));  // counter-based: seed_j = splitmix64(seed + j)
  EXPECT_EQ(d.scenario.name(), "gen#4");
  EXPECT_EQ(d.scenario.mass_error(), d.record["parameters"]["/mass_error"].get<double>());
  EXPECT_EQ(d.record["parameters"]["/disturbances/0/bound/2"], 0.25);
  const auto& bc = std::get<BoundedChannelDisturbance>(d.scenario.disturbances().at(0));
  EXPECT_EQ(bc.bound(1), d.record["parameters"]["/disturbances/0/bound/1"].get<double>());
  // The fixed entry is the scenario as written.
  EXPECT_EQ(set.draw(0).scenario.seed(), 3u);
  EXPECT_THROW(set.draw(41), std::out_of_range);
}

TEST(DisturbanceSet, DrawsFollowTheirDistributions) {
  const DisturbanceSet set = load_disturbance_set(write_temp(set_json(), "dist"));
  double lo = 1, hi = 0;
  int choice0 = 0;
  for (int k = 1; k < 41; ++k) {
    const json p = set.draw(k).record["parameters"];
    const double tn = p["/disturbances/0/bound/0"].get<double>();
    EXPECT_GE(tn, 0.0);
    EXPECT_LE(tn, 0.6);
    lo = std::min(lo, p["/mass_error"].get<double>());
    hi = std::max(hi, p["/mass_error"].get<double>());
    if (p["/disturbances/0/frequency_radps"] == json({0.5, 1.0})) ++choice0;
  }
  EXPECT_GE(lo, 0.0);
  EXPECT_LE(hi, 0.2);
  EXPECT_GT(choice0, 5);
  EXPECT_LT(choice0, 35);
  // Box-Muller: mean and standard deviation of many draws, within sampling error (5 sigma).
  ScenarioRng rng(12345);
  Distribution n;
  n.kind = DistributionKind::normal;
  n.mean = 2.0;
  n.std = 0.5;
  const int N = 200000;
  double s = 0, s2 = 0;
  for (int i = 0; i < N; ++i) {
    const double x = n.sample(rng);
    s += x;
    s2 += x * x;
  }
  const double mean = s / N, var = s2 / N - mean * mean;
  EXPECT_NEAR(mean, 2.0, 5 * 0.5 / std::sqrt(N));
  EXPECT_NEAR(std::sqrt(var), 0.5, 5 * 0.5 / std::sqrt(2.0 * N));
}

void expect_rejected(json j, const std::string& needle_pointer, const std::string& needle_rule, const std::string& name) {
  const std::string path = write_temp(j, name);
  try {
    load_disturbance_set(path);
    ADD_FAILURE() << "accepted: " << name;
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(path), std::string::npos) << m;
    EXPECT_NE(m.find(needle_pointer), std::string::npos) << m;
    EXPECT_NE(m.find(needle_rule), std::string::npos) << m;
  }
}

TEST(DisturbanceSet, StrictLoadingNamesTheFilePathAndRule) {
  json j = set_json();
  j["format"] = "quadtune.problem";
  expect_rejected(j, "/format", "quadtune.disturbance_set", "format");
  j = set_json();
  j["entries"][1]["count"] = 0;
  expect_rejected(j, "/entries/1/count", "out of range", "count");
  j = set_json();
  j["entries"][1]["colour"] = 1;
  expect_rejected(j, "/entries/1/colour", "unknown key", "unknown");
  j = set_json();
  j["entries"][1]["parameters"][0]["path"] = "/mass_eror";
  expect_rejected(j, "/entries/1/parameters/0/path", "names no value", "path");
  // Tokens that cannot index the array they meet (fuzzing: nlohmann's contains() threw on "").
  int token = 0;
  for (const char* bad : {"/disturbances//0/bound/0", "/disturbances/00/bound/0", "/disturbances/-/bound/0",
                          "/disturbances/x/bound/0", "/disturbances/0/bound/"}) {
    j = set_json();
    j["entries"][1]["parameters"][1]["path"] = bad;
    expect_rejected(j, "/entries/1/parameters/1/path", "names no value", "path_token_" + std::to_string(token++));
  }
  j = set_json();
  j["entries"][1]["parameters"][0]["distribution"]["high"] = -1.0;
  expect_rejected(j, "/entries/1/parameters/0/distribution/high", "must be >= low", "uniform");
  j = set_json();
  j["entries"][1]["parameters"][2]["distribution"]["std"] = 0.0;
  expect_rejected(j, "/entries/1/parameters/2/distribution/std", "out of range", "std");
  j = set_json();
  j["entries"][1]["template"]["seed"] = 4;
  expect_rejected(j, "/entries/1/template/seed", "not allowed", "seed");
  j = set_json();  // a draw that leaves the scenario's rule: mass_error in [0, 0.9]
  j["entries"][1]["parameters"][0]["distribution"]["high"] = 2.0;
  expect_rejected(j, "/entries/1/template/mass_error", "out of range", "drawn");
  j = set_json();
  j["entries"][0]["scenario"]["mass_error"] = -0.1;
  expect_rejected(j, "/entries/0/scenario/mass_error", "out of range", "fixed");
}

TEST(DisturbanceSet, ShippedSetsLoad) {
  for (const char* name : {"mild", "moderate", "severe", "paper"}) {
    const DisturbanceSet set = load_disturbance_set(test::source_path(std::string("problems/disturbances/") + name + ".json"));
    EXPECT_GT(set.size(), 0) << name;
    EXPECT_EQ(set.name, name);
  }
  // paper.json's first scenario is the paper problem's own scenario (problems/paper.json).
  const DisturbanceSet paper = load_disturbance_set(test::source_path("problems/disturbances/paper.json"));
  const DrawnScenario first = paper.draw(0);
  const auto& bc = std::get<BoundedChannelDisturbance>(first.scenario.disturbances().at(0));
  EXPECT_EQ(bc.bound, Eigen::Vector4d::Constant(0.5));
}

// A scenario with the given disturbances (JSON, read as a problem's scenario is).
Scenario scenario_of(const json& disturbances, std::uint64_t seed = 1) {
  json j = {{"name", "s"}, {"seed", seed}, {"mass_error", 0.0}, {"inertia_error", 0.0}, {"disturbances", disturbances}};
  JsonReader r(j, "scenario.json");
  return Scenario::realise(read_scenario_spec(r));
}

TEST(Disturbances, ConstantWorldForceAtHoverAcceleratesByFOverM) {
  const PlantModel plant = PlantModel::from_airframe(test::synthetic_airframe(RotorLayout::x, 0.0));
  const double hover = std::sqrt(plant.weight_N() / (4.0 * plant.thrust_coefficient));
  const Eigen::Vector3d F(0.6, -0.3, 0.24);
  const Scenario s = scenario_of(json::array(
      {{{"type", "external_load"}, {"quantity", "force"}, {"frame", "world"}, {"profile", "constant"}, {"amplitude", {0.6, -0.3, 0.24}}}}));
  PlantState<double> x = state_at_rest<double>(Eigen::Vector3d(1, 2, 3), Eigen::Vector4d::Constant(hover));
  PlantInput<double> u;
  u.rotor_speed_cmd_radps.setConstant(hover);
  s.apply(0.0, plant, x, u);
  const PlantState<double> dx = plant_derivative<double>(plant, x, u);
  const Eigen::Vector3d a = dx.segment<3>(3);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(a(i), F(i) / plant.mass_kg, 1e-12) << i;
  // Over 1 s of flight the vehicle moves F/(2m) t^2 along F (the rotors hold hover, attitude stays level).
  for (int k = 0; k < 1000; ++k) {
    PlantInput<double> uk;
    uk.rotor_speed_cmd_radps.setConstant(hover);
    s.apply(k * 1e-3, plant, x, uk);
    rk4_advance(plant, x, uk, 1e-3, 1);
  }
  const Eigen::Vector3d moved = position_W(x) - Eigen::Vector3d(1, 2, 3);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(moved(i), 0.5 * F(i) / plant.mass_kg, 1e-9) << i;
  // A body-axis force on a vehicle yawed by 90 degrees: body x is world y.
  const Scenario b = scenario_of(json::array(
      {{{"type", "external_load"}, {"quantity", "force"}, {"frame", "body"}, {"profile", "step"}, {"amplitude", {0.5, 0.0, 0.0}}, {"start_s", 1.0}}}));
  PlantState<double> y = state_at_rest<double>(Eigen::Vector3d::Zero(), Eigen::Vector4d::Constant(hover));
  quaternion_WB(y) = quaternion_from_euler_zyx(0.0, 0.0, std::numbers::pi / 2);
  PlantInput<double> before, after;
  before.rotor_speed_cmd_radps.setConstant(hover);
  after.rotor_speed_cmd_radps.setConstant(hover);
  b.apply(0.999, plant, y, before);
  b.apply(1.0, plant, y, after);
  EXPECT_EQ(before.force_ext_W_N, Eigen::Vector3d::Zero());
  EXPECT_NEAR(after.force_ext_W_N(0), 0.0, 1e-15);
  EXPECT_NEAR(after.force_ext_W_N(1), 0.5, 1e-15);
  // A world-axis torque about world x on the same vehicle is a torque about body -y.
  const Scenario tq = scenario_of(json::array({{{"type", "external_load"}, {"quantity", "torque"}, {"frame", "world"},
                                                {"profile", "sine"}, {"amplitude", {0.1, 0.0, 0.0}},
                                                {"frequency_radps", 2.0}, {"phase_rad", 0.5}}}));
  PlantInput<double> ut;
  tq.apply(0.3, plant, y, ut);
  EXPECT_NEAR(ut.torque_ext_B_Nm(1), -0.1 * std::sin(2.0 * 0.3 + 0.5), 1e-15);
  EXPECT_NEAR(ut.torque_ext_B_Nm(0), 0.0, 1e-15);
}

TEST(Disturbances, OneMinusCosineGustMatchesItsFormula) {
  const Scenario s = scenario_of(json::array(
      {{{"type", "gust"}, {"amplitude_mps", {3.0, 0.0, -1.0}}, {"length_m", 20.0}, {"airspeed_mps", 5.0}, {"start_s", 2.0}}}));
  const PlantModel plant = PlantModel::from_airframe(test::synthetic_airframe());
  // s = V (t - 2), v = A/2 (1 - cos(2 pi s / 20)) for 0 <= s <= 20, i.e. t in [2, 6].
  for (double t : {0.0, 1.99, 2.0, 2.5, 3.0, 4.0, 5.2, 6.0, 6.01, 9.0}) {
    const double sx = 5.0 * (t - 2.0);
    const double shape = (sx >= 0.0 && sx <= 20.0) ? 0.5 * (1.0 - std::cos(2.0 * std::numbers::pi * sx / 20.0)) : 0.0;
    const Eigen::Vector3d w = s.external_load(t, plant).wind_W_mps;
    EXPECT_NEAR(w(0), 3.0 * shape, 1e-12) << t;
    EXPECT_NEAR(w(2), -1.0 * shape, 1e-12) << t;
    EXPECT_EQ(w(1), 0.0);
  }
  EXPECT_NEAR(s.external_load(4.0, plant).wind_W_mps(0), 3.0, 1e-12);  // the peak, at half the length
}

TEST(Disturbances, MotorFailureCutsThatRotorsThrustFromItsTimeOnAndNotBefore) {
  const Problem problem = load_problem(test::source_path("problems/paper.json"));
  const Scenario healthy = scenario_of(json::array());
  const Scenario failed = scenario_of(json::array(
      {{{"type", "motor_fault"}, {"motor", 3}, {"start_s", 0.5}, {"efficiency", 0.0}, {"ramp_s", 0.0}}}));
  EXPECT_TRUE(failed.has_actuator_faults());
  EXPECT_FALSE(healthy.has_actuator_faults());
  // Ticks at 1 kHz: t = 0.499 is healthy, t = 0.5 on has eta_3 = 0.
  EXPECT_EQ(failed.motor_efficiency(0.499, Eigen::Vector4d::Ones()), Eigen::Vector4d::Ones());
  EXPECT_EQ(failed.motor_efficiency(0.5, Eigen::Vector4d::Ones()), Eigen::Vector4d(1, 1, 0, 1));
  // Through the closed loop: the plant each tick integrates has eta_3 = 0 exactly from t = 0.5.
  const PlantModel plant = failed.true_plant(PlantModel::from_airframe(problem.airframe));
  FlightTiming timing{problem.gain_set.control_rate_hz, 0.6};
  ClosedLoopSetup setup{&plant, &failed, problem.reference.get(), problem.mode, timing, problem.limits};
  QuadrotorController<double> controller(problem.gain_set);
  std::vector<double> eta3;
  std::vector<double> thrust3;
  fly_closed_loop<double>(
      setup, controller, initial_state(setup),
      [&](PlantState<double>& x, const PlantInput<double>& u, double, double dt, const PlantModel& tick) {
        eta3.push_back(tick.motor_efficiency(2));
        // Thrust of rotor 3: the z force of the plant with rotor 3 alone spinning, at level attitude.
        PlantState<double> probe = state_at_rest<double>(Eigen::Vector3d::Zero(), Eigen::Vector4d(0, 0, rotor_speeds(x)(2), 0));
        PlantInput<double> none;
        none.rotor_speed_cmd_radps = rotor_speeds(probe);
        const double az = plant_derivative<double>(tick, probe, none)(5);
        thrust3.push_back(tick.mass_kg * (az + tick.gravity_mps2));
        rk4_advance(tick, x, u, dt, 1);
      },
      [](const Tick<double>&) {});
  ASSERT_GT(eta3.size(), 510u);  // the flight may end in a crash after the failure
  for (std::size_t k = 0; k < eta3.size(); ++k) {
    EXPECT_EQ(eta3[k], k < 500 ? 1.0 : 0.0) << k;
    if (k < 500) {
      EXPECT_GT(thrust3[k], 0.01 * plant.weight_N()) << k;
    } else {
      EXPECT_NEAR(thrust3[k], 0.0, 1e-12) << k;
    }
  }
  // The simulator (through the integrator): identical to the healthy flight up to t = 0.5, then not.
  const SimulationResult a = simulate_flight(problem, problem.gain_set, healthy);
  const SimulationResult b = simulate_flight(problem, problem.gain_set, failed);
  ASSERT_GT(b.record.state.size(), 502u);
  for (std::size_t k = 0; k <= 500; ++k) ASSERT_EQ(a.record.state[k], b.record.state[k]) << k;
  EXPECT_NE(a.record.state[501], b.record.state[501]);
  // A ramp reaches its efficiency after ramp_s, linearly; thrust decay scales every rotor.
  const Scenario ramp = scenario_of(json::array(
      {{{"type", "motor_fault"}, {"motor", 1}, {"start_s", 1.0}, {"efficiency", 0.6}, {"ramp_s", 2.0}},
       {{"type", "thrust_decay"}, {"loss_per_s", 0.01}}}));
  EXPECT_NEAR(ramp.motor_efficiency(2.0, Eigen::Vector4d::Ones())(0), 0.8 * 0.98, 1e-15);
  EXPECT_NEAR(ramp.motor_efficiency(5.0, Eigen::Vector4d::Ones())(0), 0.6 * 0.95, 1e-15);
  EXPECT_NEAR(ramp.motor_efficiency(5.0, Eigen::Vector4d::Ones())(1), 0.95, 1e-15);
}

TEST(Disturbances, DrydenHasTheSpecifiedVarianceAndAutocorrelation) {
  // At 1000 ft the low-altitude forms give sigma_u = sigma_v = sigma_w and L_u = L_v = L_w = 1000 ft
  // (MIL-F-8785C); moderate: sigma_w = 0.1 W20 = 3 kt.
  DrydenSpec top;
  top.severity = DrydenSeverity::moderate;
  top.altitude_m = 304.8;
  top.duration_s = 1.0;
  ScenarioRng rng0(1);
  const DrydenTurbulence t = DrydenTurbulence::realise(top, rng0);
  EXPECT_NEAR(t.sigma_mps(2), 3.0 * 1852.0 / 3600.0, 1e-12);
  EXPECT_NEAR(t.sigma_mps(0), t.sigma_mps(2), 1e-12);
  EXPECT_NEAR(t.length_m(0), 304.8, 1e-9);
  EXPECT_NEAR(t.length_m(2), 304.8, 1e-9);

  DrydenSpec spec;
  spec.severity = DrydenSeverity::severe;
  spec.altitude_m = 10.0;
  spec.airspeed_mps = 50.0;
  spec.duration_s = 20000.0;
  spec.sample_rate_hz = 50.0;
  ScenarioRng rng(2024);
  const DrydenTurbulence d = DrydenTurbulence::realise(spec, rng);
  const DrydenSeries& series = *d.series;
  const std::size_t n = series.size();
  for (int j = 0; j < 3; ++j) {
    const double sigma = d.sigma_mps(j);
    const double T = d.length_m(j) / spec.airspeed_mps;
    double mean = 0;
    for (std::size_t k = 0; k < n; ++k) mean += series[k](j);
    mean /= static_cast<double>(n);
    auto cov = [&](std::size_t lag) {
      double c = 0;
      for (std::size_t k = 0; k + lag < n; ++k) c += (series[k](j) - mean) * (series[k + lag](j) - mean);
      return c / static_cast<double>(n - lag);
    };
    // Sampling error of the variance ~ sigma^2 sqrt(2 T / duration) (< 2 % here); 5 %.
    EXPECT_NEAR(cov(0), sigma * sigma, 0.05 * sigma * sigma) << j;
    for (double tau_over_T : {0.5, 1.0, 2.0}) {
      const auto lag = static_cast<std::size_t>(std::lround(tau_over_T * T * spec.sample_rate_hz));
      const double tau = static_cast<double>(lag) / spec.sample_rate_hz;
      const double dryden = j == 0 ? sigma * sigma * std::exp(-tau / T)
                                   : sigma * sigma * (1.0 - tau / (2.0 * T)) * std::exp(-tau / T);
      // The discretised filter's autocorrelation is the Dryden form exactly...
      EXPECT_NEAR(d.filters[static_cast<std::size_t>(j)].autocorrelation(static_cast<int>(lag)), dryden, 1e-9 * sigma * sigma)
          << j << " " << tau_over_T;
      // ...and the generated series follows it within sampling error.
      EXPECT_NEAR(cov(lag), dryden, 0.05 * sigma * sigma) << j << " " << tau_over_T;
    }
  }
  // Seeded: the same draw gives the same series; it enters through the wind, in world axes.
  ScenarioRng rng2(2024);
  EXPECT_EQ((*DrydenTurbulence::realise(spec, rng2).series)[777], series[777]);
  EXPECT_EQ(d.at(15.55), series[777]);  // heading 0: u along world x
}

// The series is made on demand, block by block (sim/scenario.hpp): the numbers are those of the
// whole series made at once in sample order (the recursion below), read in any order and from
// several threads at once, and a flight holds only the samples it reached: 2 s of an hour's spec.
TEST(Disturbances, DrydenSeriesIsMadeOnDemandWithTheNumbersOfTheWholeSeries) {
  DrydenSpec spec;
  spec.severity = DrydenSeverity::moderate;
  spec.duration_s = 3600.0;
  spec.sample_rate_hz = 100.0;
  auto realised = [&spec] {  // a fresh series of the same draw each time
    ScenarioRng rng(99);
    return DrydenTurbulence::realise(spec, rng);
  };
  const DrydenTurbulence d = realised();
  const std::size_t n = d.series->size();
  ASSERT_EQ(n, 360001u);
  // The whole series, made at once: x_0 from the stationary covariance, then per sample and axis
  // the output and the next state, two N(0, 1) draws each, in that order.
  std::vector<Eigen::Vector3d> whole(n);
  ScenarioRng noise(d.noise_seed);
  std::array<Eigen::Vector2d, 3> x;
  for (std::size_t j = 0; j < 3; ++j) {
    const double n1 = standard_normal(noise), n2 = standard_normal(noise);
    x[j] = d.filters[j].P_chol * Eigen::Vector2d(n1, n2);
  }
  for (std::size_t k = 0; k < n; ++k)
    for (std::size_t j = 0; j < 3; ++j) {
      whole[k](static_cast<Eigen::Index>(j)) = (d.filters[j].C * x[j])(0, 0);
      const double n1 = standard_normal(noise), n2 = standard_normal(noise);
      x[j] = d.filters[j].Phi * x[j] + d.filters[j].Q_chol * Eigen::Vector2d(n1, n2);
    }

  // A flight of 2 s: at most one block beyond the samples it reached.
  for (double t = 0.0; t <= 2.0; t += 0.001) d.at(t);
  EXPECT_GE(d.series->samples_made(), 201u);
  EXPECT_LE(d.series->samples_made(), 201u + 4096u);
  for (std::size_t k = 0; k <= 200; ++k) ASSERT_EQ((*d.series)[k], whole[k]) << k;

  // A fresh series read from its end first, then by four threads at once.
  const DrydenTurbulence e = realised();
  EXPECT_EQ((*e.series)[n - 1], whole[n - 1]);
  EXPECT_EQ(e.series->samples_made(), n);
  const DrydenTurbulence f = realised();
  std::vector<int> mismatches(4, 0);
  std::vector<std::thread> readers;
  for (int r = 0; r < 4; ++r)
    readers.emplace_back([&, r] {
      for (std::size_t k = static_cast<std::size_t>(r); k < n; k += 3)
        mismatches[static_cast<std::size_t>(r)] += (*f.series)[k] != whole[k] ? 1 : 0;
    });
  for (std::thread& t : readers) t.join();
  for (int r = 0; r < 4; ++r) EXPECT_EQ(mismatches[static_cast<std::size_t>(r)], 0) << r;
}

TEST(Disturbances, NewKindsDrawAfterTheExistingOnes) {
  // Appending a kind leaves the draws of the existing ones alone; Dryden draws one number.
  const json bc = {{"type", "bounded_channel"}, {"bound", {0.5, 0.5, 0.5, 0.5}}, {"frequency_radps", {0.5, 3.0}}};
  const json dryden = {{"type", "dryden"}, {"severity", "light"}, {"altitude_m", 20.0}, {"airspeed_mps", 5.0},
                       {"heading_rad", 0.0}, {"duration_s", 10.0}, {"sample_rate_hz", 100.0}};
  const Scenario a = scenario_of(json::array({bc}), 9);
  const Scenario b = scenario_of(json::array({bc, dryden}), 9);
  EXPECT_EQ(scenario_to_json(a)["disturbances"][0], scenario_to_json(b)["disturbances"][0]);
  EXPECT_EQ(a.mass_scale(), b.mass_scale());
}

TEST(Disturbances, StrictReadingOfTheNewKindsNamesThePath) {
  auto rejects = [](const json& d, const std::string& pointer) {
    json j = {{"name", "s"}, {"seed", 1}, {"mass_error", 0.0}, {"inertia_error", 0.0}, {"disturbances", {d}}};
    JsonReader r(j, "x.json");
    try {
      read_scenario_spec(r);
      ADD_FAILURE() << d.dump();
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("x.json: " + pointer), std::string::npos) << e.what();
    }
  };
  rejects({{"type", "motor_fault"}, {"motor", 5}, {"start_s", 0.5}, {"efficiency", 0.0}, {"ramp_s", 0.0}}, "/disturbances/0/motor");
  rejects({{"type", "dryden"}, {"severity", "light"}, {"altitude_m", 500.0}, {"airspeed_mps", 5.0}, {"heading_rad", 0.0},
           {"duration_s", 10.0}, {"sample_rate_hz", 100.0}},
          "/disturbances/0/altitude_m");
  rejects({{"type", "dryden"}, {"severity", "gale"}, {"altitude_m", 50.0}, {"airspeed_mps", 5.0}, {"heading_rad", 0.0},
           {"duration_s", 10.0}, {"sample_rate_hz", 100.0}},
          "/disturbances/0/severity");
  rejects({{"type", "external_load"}, {"quantity", "force"}, {"frame", "world"}, {"profile", "constant"},
           {"amplitude", {1, 0, 0}}, {"start_s", 1.0}},
          "/disturbances/0/start_s");  // start_s belongs to step only
  rejects({{"type", "gust"}, {"amplitude_mps", {1, 0, 0}}, {"length_m", 0.0}, {"airspeed_mps", 5.0}, {"start_s", 1.0}},
          "/disturbances/0/length_m");
}

json sensor_json(const std::string& quantity, json noise, json bias, double rate, int delay) {
  return {{"type", "sensor"}, {"quantity", quantity}, {"noise_std", noise}, {"bias", bias},
          {"sample_rate_hz", rate}, {"delay_ticks", delay}};
}

TEST(Sensors, NoiseHasTheConfiguredStandardDeviationAndBias) {
  const Scenario s = scenario_of(json::array({sensor_json("velocity", {0.1, 0.2, 0.3}, {1.0, 0.0, -0.5}, 1000.0, 0)}));
  SensedMeasurement<double> sensed(s, 1e-3);
  const int N = 100000;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero(), sum2 = Eigen::Vector3d::Zero();
  for (long k = 0; k < N; ++k) {
    const Measurement<double> y = sensed.observe(k, Measurement<double>{});
    sum += y.velocity_W_mps;
    sum2 += y.velocity_W_mps.cwiseProduct(y.velocity_W_mps);
    EXPECT_EQ(y.position_W_m, Eigen::Vector3d::Zero());  // other quantities untouched
  }
  const Eigen::Vector3d mean = sum / N, std = (sum2 / N - mean.cwiseProduct(mean)).cwiseSqrt();
  const Eigen::Vector3d want_std(0.1, 0.2, 0.3), want_bias(1.0, 0.0, -0.5);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(mean(i), want_bias(i), 5 * want_std(i) / std::sqrt(N)) << i;
    EXPECT_NEAR(std(i), want_std(i), 5 * want_std(i) / std::sqrt(2.0 * N)) << i;
  }
}

TEST(Sensors, AGyroErrsInBodyRates) {
  // A bias of the attitude-rate sensor is a body-rate bias: mapped back to body rates (W(eta), the
  // inverse of eq. 4, runtime/flatness.hpp) the Euler-rate error is the bias itself, at any attitude.
  const Eigen::Vector3d bias(0.01, -0.02, 0.03);
  const Scenario s =
      scenario_of(json::array({sensor_json("attitude_rate", {0, 0, 0}, {bias(0), bias(1), bias(2)}, 1000.0, 0)}));
  for (const Eigen::Vector3d& euler : {Eigen::Vector3d(0.0, 0.0, 0.0), Eigen::Vector3d(0.3, 1.0, -0.7),
                                      Eigen::Vector3d(-0.8, -0.4, 2.0)}) {
    SensedMeasurement<double> sensed(s, 1e-3);  // sampled afresh at tick 0
    Measurement<double> truth;
    truth.euler_rad = euler;
    truth.euler_rate_radps = Eigen::Vector3d(0.5, -0.2, 0.1);
    const Measurement<double> y = sensed.observe(0, truth);
    const Eigen::Vector3d body_error = body_rates_from_euler<double>(euler, y.euler_rate_radps - truth.euler_rate_radps);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(body_error(i), bias(i), 1e-15) << "attitude " << euler.transpose();
    EXPECT_EQ(y.euler_rad, euler) << "the angles are another sensor's";
  }
}

TEST(Sensors, DelayShiftsByExactlyKTicksAndTheRateHoldsSamples) {
  const Scenario s = scenario_of(json::array({sensor_json("position", {0, 0, 0}, {0, 0, 0}, 1000.0, 3),
                                              sensor_json("attitude", {0, 0, 0}, {0, 0, 0}, 100.0, 0)}));
  SensedMeasurement<double> sensed(s, 1e-3);
  for (long k = 0; k < 200; ++k) {
    Measurement<double> truth;
    truth.position_W_m.setConstant(static_cast<double>(k));
    truth.euler_rad.setConstant(0.01 * static_cast<double>(k));
    const Measurement<double> y = sensed.observe(k, truth);
    EXPECT_EQ(y.position_W_m(0), static_cast<double>(std::max(0L, k - 3))) << k;  // the oldest before 3 ticks
    EXPECT_DOUBLE_EQ(y.euler_rad(1), 0.01 * static_cast<double>(10 * (k / 10))) << k;  // 100 Hz: held 10 ticks
  }
  // A perfect sensor at the control rate leaves the flight as it was, bit for bit.
  const Problem problem = load_problem(test::source_path("problems/paper.json"));
  Problem shorter = problem;
  shorter.timing.duration_s = 1.0;
  const SimulationResult a = simulate_flight(shorter, problem.gain_set, scenario_of(json::array()));
  const SimulationResult b = simulate_flight(
      shorter, problem.gain_set, scenario_of(json::array({sensor_json("attitude", {0, 0, 0}, {0, 0, 0}, 1000.0, 0)})));
  EXPECT_EQ(a.record.state.back(), b.record.state.back());
  const SimulationResult c = simulate_flight(
      shorter, problem.gain_set, scenario_of(json::array({sensor_json("attitude", {0, 0, 0}, {0, 0, 0}, 1000.0, 5)})));
  EXPECT_NE(a.record.state.back(), c.record.state.back());
}

}  // namespace
}  // namespace quadtune

namespace quadtune {
namespace {

// The set loader parses strictly like every other loader (core/strict_json.hpp): a key given twice
// is refused with its pointer, where nlohmann's own parser would keep the last value silently.
TEST(DisturbanceSet, AKeyGivenTwiceIsRefusedWithItsPointer) {
  std::string text = set_json().dump(2);
  const std::size_t at = text.find("\"name\"");
  ASSERT_NE(at, std::string::npos);
  text.insert(at, "\"name\": \"first\",\n  ");
  const std::string path = test::write_temp_file("duplicate_key.json", text);
  try {
    load_disturbance_set(path);
    ADD_FAILURE() << "a duplicate key was accepted";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(path), std::string::npos) << m;
    EXPECT_NE(m.find("/name"), std::string::npos) << m;
    EXPECT_NE(m.find("duplicate key \"name\""), std::string::npos) << m;
  }
}

}  // namespace
}  // namespace quadtune
