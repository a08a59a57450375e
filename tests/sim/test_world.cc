// The world a gain set must survive (issue 9), tested against the definitions in docs/plant.md:
// random-walk sensor bias (§5.5), command delay and per-motor time constants (§5.4), parameter
// errors of the geometry and rotors (§2.2), ground contact (§6), and training scenarios taken from a
// disturbance set (docs/formats.md §2.5). With every new coefficient absent or at its identity the
// flight is the one it was, bit for bit.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "quadtune/core/strict_json.hpp"
#include "quadtune/io/disturbance_set.hpp"
#include "quadtune/io/problem_file.hpp"
#include "quadtune/io/scenario_json.hpp"
#include "quadtune/plant/rk4.hpp"
#include "quadtune/sim/closed_loop.hpp"
#include "quadtune/sim/sensors.hpp"
#include "quadtune/sim/simulation.hpp"
#include "test_support.hpp"

namespace quadtune {
namespace {

using nlohmann::json;

json scenario_json(const json& disturbances, std::uint64_t seed = 1) {
  return {{"name", "s"}, {"seed", seed}, {"mass_error", 0.0}, {"inertia_error", 0.0}, {"disturbances", disturbances}};
}

Scenario realise(const json& j) {
  JsonReader r(j, "scenario.json");
  return Scenario::realise(read_scenario_spec(r));
}

json sensor_json(const std::string& quantity, json bias, double rate, json random_walk) {
  json s = {{"type", "sensor"}, {"quantity", quantity}, {"noise_std", {0.0, 0.0, 0.0}}, {"bias", bias},
            {"sample_rate_hz", rate}, {"delay_ticks", 0}};
  if (!random_walk.is_null()) s["random_walk_per_sqrt_s"] = random_walk;
  return s;
}

// ---- Random-walk bias (docs/plant.md §5.5) --------------------------------------------------------

// Over many scenario seeds, the sensed value of a zero truth is the bias b_n; b_n - b_0 must have mean
// 0 and variance q^2 t at every time t, whether the sensor samples slower or faster than the control rate.
TEST(RandomWalkBias, VarianceGrowsAsRandomWalkSquaredTimesTime) {
  const Eigen::Vector3d q(0.1, 0.02, 0.5), bias(0.3, -0.1, 0.0);
  struct Case {
    double rate_hz, dt;
  };
  for (const Case c : {Case{100.0, 1e-3}, Case{1000.0, 1e-2}}) {
    const std::vector<long> check_ticks = {static_cast<long>(std::lround(0.2 / c.dt)), static_cast<long>(std::lround(0.5 / c.dt)),
                                           static_cast<long>(std::lround(1.0 / c.dt))};
    const int N = 1500;
    std::vector<Eigen::Vector3d> sum(3, Eigen::Vector3d::Zero()), sum2(3, Eigen::Vector3d::Zero());
    for (int seed = 0; seed < N; ++seed) {
      const Scenario s = realise(scenario_json(
          json::array({sensor_json("attitude", {bias(0), bias(1), bias(2)}, c.rate_hz, {q(0), q(1), q(2)})}),
          static_cast<std::uint64_t>(seed)));
      SensedMeasurement<double> sensed(s, c.dt);
      std::size_t next = 0;
      for (long k = 0; k <= check_ticks.back(); ++k) {
        const Measurement<double> y = sensed.observe(k, Measurement<double>{});
        if (k == 0) {
          EXPECT_EQ(y.euler_rad, bias);  // b_0 = bias: the walk starts at sample 0
        }
        if (next < check_ticks.size() && k == check_ticks[next]) {
          const Eigen::Vector3d w = y.euler_rad - bias;
          sum[next] += w;
          sum2[next] += w.cwiseProduct(w);
          ++next;
        }
      }
    }
    for (std::size_t j = 0; j < check_ticks.size(); ++j) {
      const double t = static_cast<double>(check_ticks[j]) * c.dt;
      for (int i = 0; i < 3; ++i) {
        const double want = q(i) * q(i) * t;
        const double mean = sum[j](i) / N, var = sum2[j](i) / N - mean * mean;
        // Sampling error of a variance estimate: var sqrt(2/N); of the mean: sqrt(var/N).
        EXPECT_NEAR(var, want, 4.5 * want * std::sqrt(2.0 / N)) << "rate " << c.rate_hz << " t " << t << " component " << i;
        EXPECT_NEAR(mean, 0.0, 4.5 * std::sqrt(want / N)) << "rate " << c.rate_hz << " t " << t << " component " << i;
      }
    }
  }
}

TEST(RandomWalkBias, DrawsAfterEverythingElseAndIsRecordedOnlyWhenOn) {
  const json bc = {{"type", "bounded_channel"}, {"bound", {0.5, 0.5, 0.5, 0.5}}, {"frequency_radps", {0.5, 3.0}}};
  const json still = sensor_json("position", {0, 0, 0}, 100.0, nullptr);
  const json walking = sensor_json("position", {0, 0, 0}, 100.0, {0.01, 0.01, 0.01});
  const json a = scenario_to_json(realise(scenario_json(json::array({still, bc}), 5)));
  json b = scenario_to_json(realise(scenario_json(json::array({walking, bc}), 5)));
  // The walk's seed comes after every other draw: the sensor's noise seed and the bounded channel's
  // values are those of the sensor without a walk.
  EXPECT_TRUE(b["disturbances"][0].contains("walk_seed"));
  EXPECT_FALSE(a["disturbances"][0].contains("walk_seed"));
  EXPECT_FALSE(a["disturbances"][0].contains("random_walk_per_sqrt_s"));
  b["disturbances"][0].erase("walk_seed");
  b["disturbances"][0].erase("random_walk_per_sqrt_s");
  EXPECT_EQ(a, b);
}

// ---- Command delay (docs/plant.md §5.4) --------------------------------------------------------------

// The plant receives at tick k the command the controller computed at tick k - d, and before d ticks
// the initial rotor speeds; without the kind it receives the command of the same tick.
TEST(CommandDelay, ShiftsTheMotorCommandsByExactlyKTicks) {
  Problem problem = load_problem(test::source_path("problems/paper.json"));
  problem.timing.duration_s = 0.5;
  const PlantModel plant = PlantModel::from_airframe(problem.airframe);
  for (int d : {0, 1, 4}) {
    const Scenario scenario =
        realise(scenario_json(d == 0 ? json::array() : json::array({{{"type", "command_delay"}, {"delay_ticks", d}}})));
    EXPECT_EQ(scenario.command_delay_ticks(), d);
    ClosedLoopSetup setup{&plant, &scenario, problem.reference.get(), problem.mode, problem.timing, problem.limits};
    QuadrotorController<double> controller(problem.gain_set);
    const PlantState<double> x0 = initial_state(setup);
    std::vector<Eigen::Vector4d> commanded, received;
    fly_closed_loop<double>(
        setup, controller, x0,
        [&](PlantState<double>& x, const PlantInput<double>& u, double, double h) {
          received.push_back(u.rotor_speed_cmd_radps);
          rk4_advance(plant, x, u, h, 1);
        },
        [&](const Tick<double>& tick) { commanded.push_back(tick.telemetry.rotor_speed_cmd_radps); });
    ASSERT_EQ(received.size() + 1, commanded.size());  // the last tick advances nothing
    for (std::size_t k = 0; k < received.size(); ++k) {
      if (k < static_cast<std::size_t>(d))
        EXPECT_EQ(received[k], Eigen::Vector4d(rotor_speeds(x0))) << "d " << d << " k " << k;
      else
        EXPECT_EQ(received[k], commanded[k - static_cast<std::size_t>(d)]) << "d " << d << " k " << k;
    }
    // The commands change, so a shift by another number of ticks would be seen.
    EXPECT_NE(commanded[10], commanded[11]);
  }
}

// ---- Parameter errors (docs/plant.md §2.2) ----------------------------------------------------------

PlantModel true_plant_with(const json& errors, const json& disturbances = json::array(),
                           RotorLayout layout = RotorLayout::x) {
  json j = scenario_json(disturbances);
  for (const auto& [key, value] : errors.items()) j[key] = value;
  return realise(j).true_plant(PlantModel::from_airframe(test::synthetic_airframe(layout)));
}

// Body torque and specific thrust (a_z + g) at rest, level, with the rotors at speeds Omega.
struct Wrench {
  Eigen::Vector3d torque;
  double specific_thrust;
};
Wrench wrench_at(const PlantModel& m, const Eigen::Vector4d& Omega) {
  const PlantState<double> x = state_at_rest<double>(Eigen::Vector3d::Zero(), Omega);
  PlantInput<double> u;
  u.rotor_speed_cmd_radps = Omega;
  const PlantState<double> dx = plant_derivative<double>(m, x, u);
  // At zero body rates I w_dot = M exactly (no gyroscopic term).
  return {m.inertia_kgm2.cwiseProduct(dx.segment<3>(state_index::w)), dx(state_index::v + 2) + m.gravity_mps2};
}

double hover_speed(const PlantModel& m) { return std::sqrt(m.weight_N() / (4.0 * m.thrust_coefficient)); }

// At hover speeds the thrust T = m g acts at the rotors' centre, -c from the centre of mass:
// M = (-c) x (T e_z) = (-c_y T, c_x T, 0).
TEST(ParameterErrors, CentreOfMassOffsetGivesTheAnalyticHoverTorque) {
  const Eigen::Vector3d c(0.012, -0.021, 0.005);
  for (RotorLayout layout : {RotorLayout::x, RotorLayout::plus}) {
    const PlantModel nominal = true_plant_with(json::object(), json::array(), layout);
    const PlantModel m = true_plant_with({{"com_offset_m", {c(0), c(1), c(2)}}}, json::array(), layout);
    const double T = m.weight_N();
    const Wrench w = wrench_at(m, Eigen::Vector4d::Constant(hover_speed(m)));
    const Eigen::Vector3d want = (-c).cross(Eigen::Vector3d(0.0, 0.0, T));
    EXPECT_NEAR(w.torque(0), want(0), 1e-12 * T) << static_cast<int>(layout);
    EXPECT_NEAR(w.torque(1), want(1), 1e-12 * T) << static_cast<int>(layout);
    EXPECT_NEAR(w.torque(2), 0.0, 1e-12 * T) << static_cast<int>(layout);
    EXPECT_NEAR(w.specific_thrust, nominal.gravity_mps2, 1e-12);  // the thrust itself is unchanged
    EXPECT_EQ(wrench_at(nominal, Eigen::Vector4d::Constant(hover_speed(nominal))).torque, Eigen::Vector3d::Zero());
  }
}

const Eigen::Vector4d kUneven(610.0, 540.0, 575.0, 497.0);  // rad/s: roll, pitch and yaw torques all non-zero

TEST(ParameterErrors, ArmScaleChangesTheRollAndPitchTorquesByTheExactFactor) {
  const double s = 1.27;
  const Wrench nominal = wrench_at(true_plant_with(json::object()), kUneven);
  const Wrench scaled = wrench_at(true_plant_with({{"arm_scale", s}}), kUneven);
  ASSERT_GT(std::abs(nominal.torque(0)), 1e-4);
  ASSERT_GT(std::abs(nominal.torque(1)), 1e-4);
  // Exact up to rounding: the torque is a sum of terms of both signs, so 1e-12 rather than 1 ulp.
  EXPECT_NEAR(scaled.torque(0) / nominal.torque(0), s, 1e-12);
  EXPECT_NEAR(scaled.torque(1) / nominal.torque(1), s, 1e-12);
  EXPECT_EQ(scaled.torque(2), nominal.torque(2));  // the reaction torques have no lever arm
  EXPECT_EQ(scaled.specific_thrust, nominal.specific_thrust);
}

TEST(ParameterErrors, ThrustAndTorqueCoefficientScalesChangeThrustAndYawTorqueByTheirFactors) {
  const double sb = 1.13, sk = 0.81;
  const PlantModel nominal_plant = true_plant_with(json::object());
  const Eigen::Vector4d hover = Eigen::Vector4d::Constant(hover_speed(nominal_plant));
  const PlantModel b_plant = true_plant_with({{"thrust_coefficient_scale", sb}});
  // Hover thrust at the nominal hover speeds: m (a_z + g) = sb m g.
  EXPECT_NEAR(wrench_at(b_plant, hover).specific_thrust / wrench_at(nominal_plant, hover).specific_thrust, sb, 1e-14);
  EXPECT_NEAR(wrench_at(b_plant, hover).specific_thrust, sb * nominal_plant.gravity_mps2, 1e-12);
  // The true plant's hover speed, where every flight starts (closed_loop.cc), follows b'.
  EXPECT_NEAR(hover_speed(b_plant), hover_speed(nominal_plant) / std::sqrt(sb), 1e-9);
  // The torque coefficient scales the yaw torque only.
  const Wrench nominal = wrench_at(nominal_plant, kUneven);
  const Wrench k_scaled = wrench_at(true_plant_with({{"torque_coefficient_scale", sk}}), kUneven);
  ASSERT_GT(std::abs(nominal.torque(2)), 1e-5);
  EXPECT_NEAR(k_scaled.torque(2) / nominal.torque(2), sk, 1e-14);
  EXPECT_EQ(k_scaled.torque.head<2>(), nominal.torque.head<2>());
  EXPECT_EQ(k_scaled.specific_thrust, nominal.specific_thrust);
}

// ---- Per-motor time constants (docs/plant.md §5.4) ----------------------------------------------------

// After a step of the command each motor follows Omega_cmd + (Omega_0 - Omega_cmd) exp(-t / tau_i) with
// its own tau_i = s_tau sigma_i tau_m.
TEST(MotorTimeConstant, EachMotorFollowsItsOwnFirstOrderResponse) {
  const Eigen::Vector4d sigma(1.0, 2.0, 0.5, 1.5);
  const double s_tau = 1.2, tau_m = 0.02;
  const PlantModel m = true_plant_with({{"motor_time_constant_scale", s_tau}},
                                       json::array({{{"type", "motor_time_constant"},
                                                     {"scale", {sigma(0), sigma(1), sigma(2), sigma(3)}}}}));
  const Eigen::Vector4d tau = tau_m * s_tau * sigma;
  for (int i = 0; i < 4; ++i) EXPECT_DOUBLE_EQ(m.motor_time_constants_s(i), tau(i)) << i;
  const double start = 400.0, target = 600.0;
  PlantState<double> x = state_at_rest<double>(Eigen::Vector3d::Zero(), Eigen::Vector4d::Constant(start));
  PlantInput<double> u;
  u.rotor_speed_cmd_radps.setConstant(target);
  const double dt = 1e-3;
  for (int k = 1; k <= 60; ++k) {
    rk4_advance(m, x, u, dt, 4);
    const double t = k * dt;
    for (int i = 0; i < 4; ++i) {
      const double want = target + (start - target) * std::exp(-t / tau(i));
      EXPECT_NEAR(x(state_index::rotor + i), want, 1e-7 * target) << "motor " << i + 1 << " t " << t;
    }
  }
  // Four equal scales of 1 leave the plant as it was, bit for bit.
  const PlantModel ones = true_plant_with(json::object(), json::array({{{"type", "motor_time_constant"}, {"scale", {1, 1, 1, 1}}}}));
  const PlantModel plain = true_plant_with(json::object());
  PlantState<double> x1 = state_at_rest<double>(Eigen::Vector3d::Zero(), Eigen::Vector4d::Constant(start)), x2 = x1;
  for (int k = 0; k < 20; ++k) {
    rk4_advance(ones, x1, u, dt, 4);
    rk4_advance(plain, x2, u, dt, 4);
  }
  EXPECT_EQ(x1, x2);
}

// ---- The identity changes nothing -----------------------------------------------------------------------

// Every new key given at its identity (offset 0, scales 1, a delay of 0, a walk of 0) flies the
// flight of a scenario without them, bit for bit, and records the same scenario.
TEST(ParameterErrors, IdentityValuesLeaveTheFlightBitForBit) {
  Problem problem = load_problem(test::source_path("problems/x500_figure_eight.json"));
  problem.timing.duration_s = 1.0;
  json plain = scenario_json(json::array({sensor_json("attitude", {0.01, 0, 0}, 250.0, nullptr)}), 3);
  json identity = plain;
  identity["com_offset_m"] = {0.0, 0.0, 0.0};
  identity["arm_scale"] = 1.0;
  identity["thrust_coefficient_scale"] = 1.0;
  identity["torque_coefficient_scale"] = 1.0;
  identity["motor_time_constant_scale"] = 1.0;
  identity["disturbances"][0]["random_walk_per_sqrt_s"] = {0.0, 0.0, 0.0};
  identity["disturbances"].push_back({{"type", "command_delay"}, {"delay_ticks", 0}});
  identity["disturbances"].push_back({{"type", "motor_time_constant"}, {"scale", {1.0, 1.0, 1.0, 1.0}}});
  const SimulationResult a = simulate_flight(problem, problem.gain_set, realise(plain));
  const SimulationResult b = simulate_flight(problem, problem.gain_set, realise(identity));
  EXPECT_EQ(a.record.state, b.record.state);
  EXPECT_EQ(a.record.rotor_command, b.record.rotor_command);
  json ja = scenario_to_json(realise(plain)), jb = scenario_to_json(realise(identity));
  jb["disturbances"].erase(2);
  jb["disturbances"].erase(1);
  EXPECT_EQ(ja, jb);
}

// ---- Ground contact (docs/plant.md §6) -------------------------------------------------------------------

// The paper's reference z = sin t dips to -1 m: with the ground at -0.5 m the flight ends at the first
// tick whose altitude is below it (found in the flight without a ground), crashed with reason "ground",
// and up to that tick it is the flight without a ground.
TEST(Ground, EndsTheFlightAtTheCrossingTickWithReasonGroundAndNotBefore) {
  Problem problem = load_problem(test::source_path("problems/paper.json"));
  problem.timing.duration_s = 6.0;
  const Scenario scenario = Scenario::nominal();
  const SimulationResult free = simulate_flight(problem, problem.gain_set, scenario);
  ASSERT_FALSE(free.record.outcome.crashed);
  const double ground = -0.5;
  std::size_t crossing = 0;
  while (crossing < free.record.state.size() && !(free.record.state[crossing](2) < ground)) ++crossing;
  ASSERT_LT(crossing, free.record.state.size());
  ASSERT_GT(crossing, 1000u);

  Problem grounded = problem;
  grounded.limits.ground_z_m = ground;
  const SimulationResult hit = simulate_flight(grounded, problem.gain_set, scenario);
  EXPECT_TRUE(hit.record.outcome.crashed);
  EXPECT_EQ(hit.record.outcome.crash_reason, "ground");
  EXPECT_EQ(hit.metrics.crash_reason, "ground");
  EXPECT_DOUBLE_EQ(hit.record.outcome.crash_time_s, static_cast<double>(crossing) * problem.timing.period_s());
  ASSERT_EQ(hit.record.state.size(), crossing);  // ticks 0 .. crossing - 1 flown
  for (std::size_t k = 0; k < crossing; ++k) ASSERT_EQ(hit.record.state[k], free.record.state[k]) << k;

  // A ground below the whole flight changes nothing.
  Problem deep = problem;
  deep.limits.ground_z_m = -5.0;
  const SimulationResult deep_flight = simulate_flight(deep, problem.gain_set, scenario);
  EXPECT_FALSE(deep_flight.record.outcome.crashed);
  EXPECT_EQ(deep_flight.record.state, free.record.state);
}

// ---- Training scenarios from a disturbance set (docs/formats.md §2.5) ----------------------------------

// A problem in a directory of its own whose training names a set by a relative path.
struct TrainingProblem {
  std::string dir;
  std::string problem;
  std::string set;
};

TrainingProblem training_problem(const std::string& name, const json& training) {
  TrainingProblem t;
  t.dir = test::temp_path(name);
  std::filesystem::create_directories(t.dir + "/sets");
  t.set = t.dir + "/sets/world.json";
  std::filesystem::copy_file(test::source_path("problems/disturbances/severe_world.json"), t.set,
                             std::filesystem::copy_options::overwrite_existing);
  json p = JsonReader::parse_file(test::source_path("problems/paper.json"));
  p["airframe"] = test::source_path("problems/airframes/paper.json");
  p["gain_set"] = test::source_path("problems/" + p["gain_set"].get<std::string>());
  p["tuning"]["training_scenarios"] = training;
  t.problem = t.dir + "/problem.json";
  std::ofstream(t.problem) << p.dump(2);
  return t;
}

// Training on a set flies held-out draws (docs/formats.md §4.2): sample 2^24 + i of its generator,
// realised as that sample would be, and never one of the scenarios validate --set flies.
TEST(TrainingSet, AProblemWhoseTrainingNamesASetFliesHeldOutDraws) {
  const int count = 4;
  const TrainingProblem t = training_problem("named", {{"set", "sets/world.json"}, {"count", count}});
  TunableProblem tunable = load_tunable_problem(t.problem);
  ASSERT_TRUE(tunable.tuning.training_set);
  ASSERT_EQ(tunable.tuning.training_set->sets.size(), 1u);
  EXPECT_EQ(tunable.tuning.training_set->sets[0].file, std::filesystem::path(t.set).lexically_normal().string());
  EXPECT_EQ(tunable.tuning.training_count, count);
  const DisturbanceSet set = load_disturbance_set(t.set);
  EXPECT_EQ(tunable.tuning.training_set->sets[0].sha256, set.sha256);
  const std::vector<Scenario> training = tunable.tuning.training_scenarios();
  ASSERT_EQ(training.size(), static_cast<std::size_t>(count));
  const json generator = JsonReader::parse_file(t.set)["entries"][0];
  for (int i = 0; i < count; ++i) {
    const Scenario& s = training[static_cast<std::size_t>(i)];
    ASSERT_TRUE(s.is_sample());
    EXPECT_EQ(s.sample_index(), kPoolStride + i);  // pool 1 (training), one generator
    EXPECT_EQ(s.sample_base_seed(), generator["seed"].get<std::uint64_t>());
    EXPECT_EQ(scenario_to_json(s), scenario_to_json(set.draw_held_out(DrawPool::training, i).scenario));
  }
  // None is one of the set's own scenarios, which validate --set flies; the check pool is another.
  std::vector<json> drawn;
  for (const Scenario& s : training) drawn.push_back(scenario_to_json(s));
  for (int k = 0; k < set.size(); ++k) {
    const json own = scenario_to_json(set.draw(k).scenario);
    for (const json& d : drawn) ASSERT_NE(d, own) << k;
  }
  for (int i = 0; i < count; ++i)
    EXPECT_EQ(set.draw_held_out(DrawPool::check, i).scenario.sample_index(), 2 * kPoolStride + i);
  EXPECT_NE(scenario_to_json(set.draw_held_out(DrawPool::check, 0).scenario), scenario_to_json(training[0]));
}

// Two sets are drawn in turn: scenario i is draw i / 2 of set i mod 2.
TEST(TrainingSet, SeveralSetsAreDrawnInTurn) {
  const TrainingProblem t = training_problem("two", {{"sets", {"sets/world.json", "sets/other.json"}}, {"count", 5}});
  std::filesystem::copy_file(test::source_path("problems/disturbances/moderate.json"), t.dir + "/sets/other.json",
                             std::filesystem::copy_options::overwrite_existing);
  TunableProblem tunable = load_tunable_problem(t.problem);
  ASSERT_EQ(tunable.tuning.training_set->sets.size(), 2u);
  const DisturbanceSet world = load_disturbance_set(t.set), other = load_disturbance_set(t.dir + "/sets/other.json");
  const std::vector<Scenario> training = tunable.tuning.training_scenarios();
  ASSERT_EQ(training.size(), 5u);
  for (int i = 0; i < 5; ++i) {
    const DisturbanceSet& from = i % 2 == 0 ? world : other;
    EXPECT_EQ(scenario_to_json(training[static_cast<std::size_t>(i)]),
              scenario_to_json(from.draw_held_out(DrawPool::training, i / 2).scenario)) << i;
  }
}

TEST(TrainingSet, StrictErrorsNameTheFileThePointerAndTheRule) {
  // A set of fixed scenarios alone has nothing to draw held out.
  const TrainingProblem fixed = training_problem("fixed", {{"set", "sets/world.json"}, {"count", 4}});
  {
    json set = JsonReader::parse_file(fixed.set);
    const json scenario = set["entries"][0]["template"];
    set["entries"] = {{{"type", "scenario"}, {"scenario", scenario}}};
    set["entries"][0]["scenario"]["seed"] = 3;
    std::ofstream(fixed.set) << set.dump(2);
  }
  QUADTUNE_EXPECT_INPUT_ERROR([&] { load_tunable_problem(fixed.problem); },
                              fixed.problem + ": /tuning/training_scenarios/set", "has no monte_carlo entry");
  const TrainingProblem both_sets = training_problem(
      "both_sets", {{"set", "sets/world.json"}, {"sets", {"sets/world.json"}}, {"count", 2}});
  QUADTUNE_EXPECT_INPUT_ERROR([&] { load_tunable_problem(both_sets.problem); },
                              both_sets.problem + ": /tuning/training_scenarios/sets", "must be absent when set is given");
  const TrainingProblem missing = training_problem("missing", {{"set", "sets/none.json"}, {"count", 2}});
  QUADTUNE_EXPECT_INPUT_ERROR([&] { load_tunable_problem(missing.problem); },
                              missing.problem + ": /tuning/training_scenarios/set", "sets/none.json");
  const TrainingProblem both = training_problem(
      "both", {{"set", "sets/world.json"}, {"count", 2}, {"scenario", scenario_json(json::array())}});
  QUADTUNE_EXPECT_INPUT_ERROR([&] { load_tunable_problem(both.problem); }, both.problem + ": /tuning/training_scenarios/scenario");
  const TrainingProblem zero = training_problem("zero", {{"set", "sets/world.json"}, {"count", 0}});
  QUADTUNE_EXPECT_INPUT_ERROR([&] { load_tunable_problem(zero.problem); }, zero.problem + ": /tuning/training_scenarios/count",
                              "must be an integer in [1, 1000]");
}

// ---- Strict reading of the new keys ---------------------------------------------------------------------

TEST(WorldKeys, StrictReadingNamesTheFilePointerAndRule) {
  auto rejects = [](const json& j, const std::string& pointer, const std::string& rule) {
    JsonReader r(j, "x.json");
    QUADTUNE_EXPECT_INPUT_ERROR([&] { read_scenario_spec(r); }, "x.json: " + pointer, rule);
  };
  auto with = [](const std::string& key, const json& value) {
    json j = scenario_json(json::array());
    j[key] = value;
    return j;
  };
  rejects(with("arm_scale", 2.5), "/arm_scale", "must be in [0.5, 2]");
  // Five Dryden entries of 1e6 samples each, every one within its own bound: 5e6 in all.
  json dryden = {{"type", "dryden"}, {"severity", "light"}, {"altitude_m", 10.0}, {"airspeed_mps", 5.0},
                 {"heading_rad", 0.0}, {"duration_s", 1000.0}, {"sample_rate_hz", 1000.0}};
  rejects(scenario_json(json::array({dryden, dryden, dryden, dryden, dryden})), "/disturbances",
          "hold 5e+06 samples in all");
  {
    const json four = scenario_json(json::array({dryden, dryden, dryden, dryden}));
    JsonReader r(four, "x.json");
    EXPECT_EQ(read_scenario_spec(r).disturbances.size(), 4u);  // 4e6: at the bound
  }
  rejects(with("thrust_coefficient_scale", 0.4), "/thrust_coefficient_scale", "must be in [0.5, 2]");
  rejects(with("torque_coefficient_scale", 3), "/torque_coefficient_scale", "must be in [0.5, 2]");
  rejects(with("motor_time_constant_scale", 0.0), "/motor_time_constant_scale", "must be in (0, 10]");
  rejects(with("com_offset_m", {0.0, 0.0}), "/com_offset_m", "3");
  rejects(with("com_offset_m", {0.0, 1.5, 0.0}), "/com_offset_m/1", "must be in [-1, 1]");
  rejects(scenario_json(json::array({{{"type", "command_delay"}, {"delay_ticks", -1}}})), "/disturbances/0/delay_ticks",
          "[0, 1000]");
  rejects(scenario_json(json::array({{{"type", "motor_time_constant"}, {"scale", {1, 1, 0, 1}}}})),
          "/disturbances/0/scale/2", "must be in (0, 10]");
  rejects(scenario_json(json::array({sensor_json("velocity", {0, 0, 0}, 100.0, {0.0, -0.1, 0.0})})),
          "/disturbances/0/random_walk_per_sqrt_s/1", "must be in [0, 100]");
  // The ground, in a problem's crash limits.
  json p = JsonReader::parse_file(test::source_path("problems/paper.json"));
  p["airframe"] = test::source_path("problems/airframes/paper.json");
  p["gain_set"] = test::source_path("problems/" + p["gain_set"].get<std::string>());
  p["flight"]["crash_limits"]["ground_z_m"] = 2e4;
  const std::string file = test::write_temp_file("ground.json", p.dump());
  QUADTUNE_EXPECT_INPUT_ERROR([&] { load_problem(file); }, file + ": /flight/crash_limits/ground_z_m", "must be in [-10000, 10000]");
  p["flight"]["crash_limits"]["ground_z_m"] = -0.25;
  EXPECT_EQ(load_problem(test::write_temp_file("ground_ok.json", p.dump())).limits.ground_z_m, -0.25);
}

}  // namespace
}  // namespace quadtune
