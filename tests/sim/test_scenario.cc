// Scenarios: seeded realisations are reproducible, bounded and applied to the plant exactly as the
// paper's additive channel disturbance; the spec format is strict.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>
#include <random>

#include "quadtune/io/scenario_json.hpp"
#include "quadtune/core/strict_json.hpp"
#include "test_support.hpp"

namespace quadtune {
namespace {

using nlohmann::json;

json spec_json() {
  return {{"name", "gusty"},
          {"seed", 1},
          {"mass_error", 0.1},
          {"inertia_error", 0.2},
          {"disturbances", {{{"type", "bounded_channel"}, {"bound", {0.5, 0.4, 0.3, 0.2}}, {"frequency_radps", {0.5, 3.0}}}}}};
}

ScenarioSpec spec(std::uint64_t seed = 1) {
  json j = spec_json();
  j["seed"] = seed;
  JsonReader r(j, "scenario.json");
  return read_scenario_spec(r);
}

const BoundedChannelDisturbance& bounded(const Scenario& s) {
  return std::get<BoundedChannelDisturbance>(s.disturbances().at(0));
}

TEST(Scenario, SameSeedSameRealisationDifferentSeedsDiffer) {
  EXPECT_EQ(scenario_to_json(Scenario::realise(spec(7))).dump(), scenario_to_json(Scenario::realise(spec(7))).dump());
  EXPECT_NE(scenario_to_json(Scenario::realise(spec(7))).dump(), scenario_to_json(Scenario::realise(spec(8))).dump());
  EXPECT_NE(Scenario::realise(spec(7)).mass_scale(), Scenario::realise(spec(8)).mass_scale());
  EXPECT_EQ(scenario_to_json(Scenario::realise(spec(7)))["seed"], 7);
}

TEST(Scenario, DrawsAreTheSameOnEveryPlatform) {
  // mt19937_64's 10000th output for the default seed is fixed by the C++ standard; our mapping to
  // [0, 1) uses only its top 53 bits.
  std::mt19937_64 engine;
  engine.discard(9999);
  EXPECT_EQ(engine(), 9981545732273789042ULL);
  ScenarioRng rng(5489u);  // the standard's default seed
  std::mt19937_64 reference(5489u);
  EXPECT_EQ(rng.uniform01(), static_cast<double>(reference() >> 11) / 9007199254740992.0);
  // Pinned values: changing the seeding, the mapping or the draw order changes every recorded scenario.
  EXPECT_EQ(splitmix64(0), 0xe220a8397b1dcdafULL);  // the reference implementation's first output
  EXPECT_EQ(std::mt19937_64(1)(), 2469588189546311528ULL);
  const Scenario s = Scenario::realise(spec(1));  // mass first: 1 + U(-0.1, 0.1), u = (x >> 11) 2^-53
  EXPECT_EQ(s.mass_scale(), 1.0 + (-0.1 + 0.2 * (static_cast<double>(2469588189546311528ULL >> 11) * 0x1.0p-53)));
  EXPECT_DOUBLE_EQ(s.mass_scale(), 0.92677532880250646);
  EXPECT_DOUBLE_EQ(s.inertia_scale()(2), 0.8084096913666908);
  EXPECT_DOUBLE_EQ(bounded(s).phase_rad(3), 1.5694009784696967);  // the last draw
}

TEST(Scenario, MonteCarloSamplesUseSplitmixSeedsAndReplay) {
  const ScenarioSpec s = spec(42);
  const auto samples = realise_many(s, 5);
  ASSERT_EQ(samples.size(), 5u);
  for (int i = 0; i < 5; ++i) {
    const Scenario& sample = samples[static_cast<std::size_t>(i)];
    EXPECT_EQ(sample.seed(), splitmix64(42 + static_cast<std::uint64_t>(i)));
    EXPECT_EQ(sample.name(), "gusty#" + std::to_string(i));
    EXPECT_EQ(scenario_to_json(sample)["monte_carlo"], json({{"base_seed", 42}, {"index", i}}));
    // Replaying the recorded seed gives the same draws.
    ScenarioSpec replay = s;
    replay.seed = sample.seed();
    EXPECT_EQ(Scenario::realise(replay).mass_scale(), sample.mass_scale());
    EXPECT_EQ(scenario_to_json(Scenario::realise(replay))["disturbances"], scenario_to_json(sample)["disturbances"]);
    if (i > 0) {
      EXPECT_NE(sample.mass_scale(), samples[static_cast<std::size_t>(i - 1)].mass_scale());
    }
  }
  EXPECT_TRUE(realise_many(s, 0).empty());
}

TEST(Scenario, DisturbanceStaysWithinItsBoundAndNearlyReachesIt) {
  const Eigen::Vector4d bound(0.5, 0.4, 0.3, 0.2);
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    const Scenario s = Scenario::realise(spec(seed));
    const BoundedChannelDisturbance& d = bounded(s);
    EXPECT_EQ(d.bound, bound);
    for (int i = 0; i < 4; ++i) {
      EXPECT_LE(std::abs(d.offset(i)), 0.5);
      EXPECT_GE(d.frequency_radps(i), 0.5);
      EXPECT_LE(d.frequency_radps(i), 3.0);
      EXPECT_GE(d.phase_rad(i), 0.0);
      EXPECT_LT(d.phase_rad(i), 2.0 * std::numbers::pi);
    }
    Eigen::Vector4d peak = Eigen::Vector4d::Zero();
    for (double t = 0.0; t <= 60.0; t += 1e-3) {  // 60 s spans >= 4 periods of the slowest sine
      const Eigen::Vector4d v = d.at(t).cwiseAbs();
      for (int i = 0; i < 4; ++i) ASSERT_LE(v(i), bound(i) * (1.0 + 1e-15)) << "seed " << seed << " t " << t;
      peak = peak.cwiseMax(v);
    }
    for (int i = 0; i < 4; ++i) EXPECT_GT(peak(i), 0.999 * bound(i)) << "seed " << seed << " channel " << i;
  }
}

TEST(Scenario, TruePlantCarriesTheDrawnScales) {
  const PlantModel nominal = PlantModel::from_airframe(test::synthetic_airframe());
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    const Scenario s = Scenario::realise(spec(seed));
    EXPECT_LE(std::abs(s.mass_scale() - 1.0), 0.1);
    EXPECT_LE((s.inertia_scale().array() - 1.0).abs().maxCoeff(), 0.2);
    const PlantModel truth = s.true_plant(nominal);
    EXPECT_EQ(truth.mass_kg, nominal.mass_kg * s.mass_scale());
    EXPECT_EQ(truth.inertia_kgm2, nominal.inertia_kgm2.cwiseProduct(s.inertia_scale()));
    EXPECT_EQ(truth.thrust_coefficient, nominal.thrust_coefficient);
    EXPECT_EQ(scenario_to_json(s)["mass_scale"], s.mass_scale());
  }
  const Scenario s = Scenario::realise(spec(3));
  EXPECT_NE(s.inertia_scale()(0), s.inertia_scale()(1));  // independent draws
}

// A fixed offset (a payload: mass_scale 1.15) multiplies the drawn error of the same seed, whose
// draws it leaves as they were: the same bits as scaling the scenario without it.
TEST(Scenario, FixedMassAndInertiaScalesMultiplyTheDrawnOnes) {
  const PlantModel nominal = PlantModel::from_airframe(test::synthetic_airframe());
  for (std::uint64_t seed = 0; seed < 5; ++seed) {
    json j = spec_json();
    j["seed"] = seed;
    const Scenario drawn = Scenario::realise(spec(seed));
    j["mass_scale"] = 1.15;
    j["inertia_scale"] = {1.0, 0.8, 1.25};
    JsonReader r(j, "scenario.json");
    const Scenario offset = Scenario::realise(read_scenario_spec(r));
    EXPECT_EQ(offset.mass_scale(), 1.15 * drawn.mass_scale());
    EXPECT_EQ(offset.inertia_scale(), Eigen::Vector3d(1.0, 0.8, 1.25).cwiseProduct(drawn.inertia_scale()));
    EXPECT_EQ(offset.true_plant(nominal).mass_kg, nominal.mass_kg * (1.15 * drawn.mass_scale()));
    EXPECT_EQ(bounded(offset).phase_rad, bounded(drawn).phase_rad);  // every later draw as it was
  }
  json j = spec_json();
  j["mass_error"] = 0.0;
  j["mass_scale"] = 1.15;
  JsonReader r(j, "scenario.json");
  EXPECT_EQ(Scenario::realise(read_scenario_spec(r)).true_plant(nominal).mass_kg, nominal.mass_kg * 1.15);
}

TEST(Scenario, ApplyAddsMassAndInertiaTimesTheChannelDisturbance) {
  const Scenario s = Scenario::realise(spec(11));
  const PlantModel truth = s.true_plant(PlantModel::from_airframe(test::synthetic_airframe()));
  for (double t : {0.0, 0.37, 5.0}) {
    PlantInput<double> u;
    u.rotor_speed_cmd_radps = Eigen::Vector4d(400, 410, 420, 430);
    u.force_ext_W_N = Eigen::Vector3d(1.0, 2.0, 3.0);
    u.torque_ext_B_Nm = Eigen::Vector3d(0.1, 0.2, 0.3);
    const PlantInput<double> before = u;
    s.apply(t, truth, u);
    const Eigen::Vector4d d = bounded(s).at(t);
    EXPECT_EQ(u.rotor_speed_cmd_radps, before.rotor_speed_cmd_radps);
    EXPECT_EQ(u.force_ext_W_N, before.force_ext_W_N + Eigen::Vector3d(0.0, 0.0, truth.mass_kg * d(0)));
    EXPECT_EQ(u.torque_ext_B_Nm, before.torque_ext_B_Nm + truth.inertia_kgm2.cwiseProduct(d.tail<3>()));
    EXPECT_EQ(u.wind_W_mps, before.wind_W_mps);

    PlantInput<float> uf;  // any scalar
    s.apply(t, truth, uf);
    EXPECT_FLOAT_EQ(uf.force_ext_W_N.z(), static_cast<float>(truth.mass_kg * d(0)));
  }
}

TEST(Scenario, NominalChangesNothing) {
  const Scenario s = Scenario::nominal();
  const PlantModel nominal = PlantModel::from_airframe(test::synthetic_airframe());
  const PlantModel truth = s.true_plant(nominal);
  EXPECT_EQ(truth.mass_kg, nominal.mass_kg);
  EXPECT_EQ(truth.inertia_kgm2, nominal.inertia_kgm2);
  PlantInput<double> u;
  u.force_ext_W_N = Eigen::Vector3d(1.0, 2.0, 3.0);
  s.apply(2.0, truth, u);
  EXPECT_EQ(u.force_ext_W_N, Eigen::Vector3d(1.0, 2.0, 3.0));
  EXPECT_EQ(u.torque_ext_B_Nm, Eigen::Vector3d::Zero());
  EXPECT_EQ(s.name(), "nominal");
  EXPECT_TRUE(scenario_to_json(s)["disturbances"].empty());
}

TEST(Scenario, ZeroErrorsGiveTheNominalPlant) {
  json j = spec_json();
  j["mass_error"] = 0.0;
  j["inertia_error"] = 0.0;
  j["disturbances"] = json::array();
  JsonReader r(j, "scenario.json");
  const Scenario s = Scenario::realise(read_scenario_spec(r));
  EXPECT_EQ(s.mass_scale(), 1.0);
  EXPECT_EQ(s.inertia_scale(), Eigen::Vector3d::Ones());
}

std::string rejection(const std::function<void(json&)>& edit) {
  json j = spec_json();
  edit(j);
  return test::rejection([&] {
    JsonReader r(j, "scenario.json", "/scenario");
    read_scenario_spec(r);
  });
}

TEST(ScenarioJson, RejectsBadSpecs) {
  EXPECT_EQ(rejection([](json& j) { j["mass_err"] = 0.1; }),
            "scenario.json: /scenario/mass_err: unknown key (check its spelling against the format's schema)");
  EXPECT_EQ(rejection([](json& j) { j.erase("seed"); }), "scenario.json: /scenario/seed: missing required key");
  EXPECT_EQ(rejection([](json& j) { j["seed"] = 1.5; }), "scenario.json: /scenario/seed: must be an integer, got number 1.5");
  EXPECT_EQ(rejection([](json& j) { j["seed"] = -1; }),
            "scenario.json: /scenario/seed: value -1 is out of range: must be an integer in [0, 9007199254740992]");
  EXPECT_EQ(rejection([](json& j) { j["seed"] = 18446744073709551615ULL; }),
            "scenario.json: /scenario/seed: value 18446744073709551615 is out of range: must be an integer in [0, "
            "9007199254740992]");
  EXPECT_EQ(rejection([](json& j) { j["mass_error"] = 0.95; }),
            "scenario.json: /scenario/mass_error: value 0.95 is out of range: must be in [0, 0.9]");
  EXPECT_EQ(rejection([](json& j) { j["name"] = ""; }), "scenario.json: /scenario/name: must not be empty");
  EXPECT_EQ(rejection([](json& j) { j["mass_scale"] = 2.5; }),
            "scenario.json: /scenario/mass_scale: value 2.5 is out of range: must be in [0.5, 2]");
  EXPECT_EQ(rejection([](json& j) { j["inertia_scale"] = {1.0, 1.0}; }),
            "scenario.json: /scenario/inertia_scale: must have exactly 3 elements, got 2");
  EXPECT_EQ(rejection([](json& j) { j["disturbances"][0]["type"] = "hurricane"; }),
            "scenario.json: /scenario/disturbances/0/type: value \"hurricane\" is not allowed: must be one of "
            "\"bounded_channel\", \"wind\", \"external_load\", \"gust\", \"dryden\", \"motor_fault\", \"thrust_decay\", \"sensor\", "
            "\"command_delay\", \"motor_time_constant\"");
  EXPECT_EQ(rejection([](json& j) { j["disturbances"][0]["bound"] = {0.5, 0.5, 0.5}; }),
            "scenario.json: /scenario/disturbances/0/bound: must have exactly 4 elements, got 3");
  EXPECT_EQ(rejection([](json& j) { j["disturbances"][0]["bound"][3] = -0.1; }),
            "scenario.json: /scenario/disturbances/0/bound/3: value -0.1 is out of range: must be in [0, 1000]");
  EXPECT_EQ(rejection([](json& j) { j["disturbances"][0]["frequency_radps"] = {3.0, 0.5}; }),
            "scenario.json: /scenario/disturbances/0/frequency_radps: must be [min, max] with min <= max");
  EXPECT_EQ(rejection([](json& j) { j["disturbances"][0]["phase"] = 0.0; }),
            "scenario.json: /scenario/disturbances/0/phase: unknown key (check its spelling against the format's "
            "schema)");
  EXPECT_EQ(rejection([](json& j) { j["seed"] = 9007199254740992LL; }), "accepted");
}

}  // namespace
}  // namespace quadtune
