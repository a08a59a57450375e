// Problem files: the shipped ones load with their sections, and the validation section and the
// wind disturbance are read strictly.
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>

#include "quadtune/io/problem_file.hpp"
#include "quadtune/runtime/gain_set_file.hpp"
#include "quadtune/io/scenario_json.hpp"
#include "quadtune/core/strict_json.hpp"
#include "test_support.hpp"

namespace quadtune {
namespace {

using nlohmann::json;

TEST(ProblemFile, ShippedProblemsLoadWithValidationAndTuning) {
  for (const char* name : {"paper", "x500_figure_eight", "crazyflie2_circle", "hummingbird_waypoints"}) {
    const Problem p = load_problem(test::source_path(std::string("problems/") + name + ".json"));
    EXPECT_EQ(p.name, name);
    EXPECT_EQ(p.sha256.size(), 64u);
    ASSERT_TRUE(p.validation.has_value()) << name;
    EXPECT_EQ(p.validation->count, 20);
    ASSERT_FALSE(p.validation->requirements.empty());
    EXPECT_EQ(p.validation->requirements.back().metric, kCrashedScenarios);
    EXPECT_EQ(p.validation->requirements.back().max, 0.0);
    EXPECT_GE(load_tunable_problem(p.file).tuning.space.size(), 1) << name;
    EXPECT_EQ(p.gain_set.mode, p.mode);
  }
}

// Edits the paper problem (with absolute paths) and returns the loader's message.
std::string rejection(const std::function<void(json&)>& edit) {
  json j = test::paper_problem_json();
  edit(j);
  static int calls = 0;  // one file per call
  const std::string path = test::write_temp_file("edited_" + std::to_string(++calls) + ".json", j.dump(2));
  return test::rejection([&] { load_problem(path); }, path);
}

TEST(ProblemFile, RejectsBadValidationSections) {
  EXPECT_EQ(rejection([](json&) {}), "accepted");
  // x is not a channel of attitude mode: the message lists the metrics that are.
  EXPECT_EQ(rejection([](json& j) { j["validation"]["requirements"][0]["metric"] = "rms_error.x"; }),
            ": /validation/requirements/0/metric: \"rms_error.x\" is not a metric of attitude mode (x and y are position "
            "mode's)");
  EXPECT_EQ(rejection([](json& j) { j["validation"]["requirements"][0]["metric"] = "rms_error.w"; }).rfind(
                ": /validation/requirements/0/metric: value \"rms_error.w\" is not allowed: did you mean \"rms_error.z\"? "
                "must be one of \"rms_error.z\"", 0),
            0u);
  EXPECT_EQ(rejection([](json& j) { j["validation"]["requirements"][0]["max"] = -0.1; }),
            ": /validation/requirements/0/max: value -0.1 is out of range: must be in [0, 1000000000]");
  EXPECT_EQ(rejection([](json& j) { j["validation"]["scenarios"].erase("count"); }),
            ": /validation/scenarios/count: missing required key");
  // The requirements object of earlier versions is refused, not half-read.
  EXPECT_EQ(rejection([](json& j) { j["validation"]["requirements"] = {{"max_crashed_scenarios", 0}}; }),
            ": /validation/requirements: must be an array of objects, got object");
}

// A flight shorter than one control period has no tick: it passed every requirement and cost nothing.
TEST(ProblemFile, RefusesAFlightOfNoTick) {
  EXPECT_EQ(rejection([](json& j) { j["flight"]["duration_s"] = 1e-9; }),
            ": /flight/duration_s: value 1e-09 is shorter than one control period (0.001 s at 1000 Hz): the flight "
            "would have no tick");
  EXPECT_EQ(rejection([](json& j) { j["flight"]["duration_s"] = 0.001; }), "accepted");
}

TEST(ProblemFile, ReadsTheFlightStart) {
  const auto start_of = [](const char* value) {
    json j = JsonReader::parse_file(test::source_path("problems/paper.json"));
    if (value) j["flight"]["start"] = value;
    j["airframe"] = test::source_path("problems/airframes/paper.json");
    j["gain_set"] = test::source_path("problems/gainsets/paper_nntsmc.json");
    return load_problem(test::write_temp_file(std::string("start_") + (value ? value : "absent") + ".json", j.dump(2))).start;
  };
  EXPECT_EQ(start_of(nullptr), FlightStart::at_rest);
  EXPECT_EQ(start_of("at_rest"), FlightStart::at_rest);
  EXPECT_EQ(start_of("on_reference"), FlightStart::on_reference);
  EXPECT_EQ(rejection([](json& j) { j["flight"]["start"] = "on_referenc"; }).rfind(
                ": /flight/start: value \"on_referenc\" is not allowed: did you mean \"on_reference\"?", 0),
            0u);
  // sin t in z has z_ddot(0) = 0, fine; a reference starting in free fall (z_ddot = -g) has no thrust to start on.
  EXPECT_EQ(rejection([](json& j) {
              j["flight"]["start"] = "on_reference";
              j["reference"]["channels"]["z"]["terms"][0]["phase_rad"] = 1.5707963267948966;
              j["reference"]["channels"]["z"]["terms"][0]["amplitude"] = 9.8;
            }),
            ": /flight/start: \"on_reference\" needs an upward thrust at t = 0: the reference's vertical acceleration "
            "+ g is 0 m/s^2 and cos(roll) cos(pitch) 1; both must be positive");
}

// docs/controller.md §8.2 on the paper problem (mass 1 kg, Ix = Iy = 0.0075, Iz = 0.013 kg m^2, errors 10 %,
// |d_i| <= 0.5, every channel sin t, g = 9.8): by hand, z: 1 * 1.1 * 0.5 + 1 * 0.1 * (9.8 + 1) = 1.63 N;
// roll: 0.0075 * 1.1 * 0.5 + 0.0075 * 0.1 * 1 = 0.004875 N m; yaw: 0.013 * 0.6 = 0.00845 N m.
TEST(ProblemFile, SwitchingGainsBelowTheWorstCaseMismatchAreNamed) {
  const Problem problem = load_problem(test::source_path("problems/paper.json"));
  EXPECT_TRUE(problem.warnings.empty());
  GainSet smc = load_gain_set(test::source_path("problems/gainsets/paper_smc.json"));
  EXPECT_TRUE(switching_gain_shortfalls(problem, smc, "smc.json").empty());  // K = 2, 0.0075, 0.0075, 0.013
  smc.gains.channel[0](smc_gain::K) = 1.6299;
  smc.gains.channel[1](smc_gain::K) = 0.004876;
  smc.gains.channel[3](smc_gain::K) = 0.00844;
  const std::vector<std::string> shortfalls = switching_gain_shortfalls(problem, smc, "smc.json");
  ASSERT_EQ(shortfalls.size(), 2u) << (shortfalls.empty() ? "" : shortfalls[0]);
  EXPECT_EQ(shortfalls[0].rfind("smc.json: /channels/z/K: the switching gain 1.6299 is not above 1.63 = 1 (1 + 0.1) 0.5 + "
                                "1 0.1 10.8 = c_nom (1 + e) delta",
                                0),
            0u)
      << shortfalls[0];
  EXPECT_EQ(shortfalls[1].rfind("smc.json: /channels/yaw/K: the switching gain 0.00844 is not above 0.00845 ", 0), 0u)
      << shortfalls[1];
  smc.gains.channel[0](smc_gain::K) = 1.6301;
  smc.gains.channel[1](smc_gain::K) = 0.004874;
  const std::vector<std::string> roll = switching_gain_shortfalls(problem, smc, "smc.json");
  ASSERT_EQ(roll.size(), 2u);
  EXPECT_EQ(roll[0].rfind("smc.json: /channels/roll/K: the switching gain 0.004874 is not above 0.004875 ", 0), 0u) << roll[0];
  // nntsmc: the condition is on the ceiling L_max (20 N in z); ANNC has no switching term.
  GainSet nntsmc = problem.gain_set;
  EXPECT_TRUE(switching_gain_shortfalls(problem, nntsmc, "g").empty());
  nntsmc.gains.channel[0](nntsmc_gain::L_max) = 1.5;
  EXPECT_EQ(switching_gain_shortfalls(problem, nntsmc, "g").size(), 1u);
  EXPECT_TRUE(
      switching_gain_shortfalls(problem, load_gain_set(test::source_path("problems/gainsets/paper_annc.json")), "g").empty());
}

TEST(ProblemFile, ReadsTheWindDisturbanceStrictly) {
  const json wind = {{"type", "wind"}, {"mean_mps", {3.0, 1.0, 0.0}}, {"gust_amplitude_mps", 1.5}, {"frequency_radps", {0.2, 1.0}}};
  EXPECT_EQ(rejection([&](json& j) { j["scenario"]["disturbances"].push_back(wind); }), "accepted");
  EXPECT_EQ(rejection([&](json& j) {
              json w = wind;
              w["frequency_radps"] = {1.0, 0.2};
              j["scenario"]["disturbances"].push_back(w);
            }),
            ": /scenario/disturbances/1/frequency_radps: must be [min, max] with min <= max");
  EXPECT_EQ(rejection([&](json& j) {
              json w = wind;
              w["gust_amplitude_mps"] = -1.0;
              j["scenario"]["disturbances"].push_back(w);
            }),
            ": /scenario/disturbances/1/gust_amplitude_mps: value -1 is out of range: must be in [0, 100]");
}

TEST(Wind, IsTheMeanPlusBoundedSeededGustsAndActsThroughDrag) {
  ScenarioSpec spec;
  spec.name = "windy";
  spec.seed = 11;
  WindSpec w;
  w.mean_W_mps = Eigen::Vector3d(3.0, 1.0, 0.0);
  w.gust_amplitude_mps = 1.5;
  spec.disturbances.push_back(w);
  const Scenario a = Scenario::realise(spec), b = Scenario::realise(spec);
  EXPECT_EQ(scenario_to_json(a).dump(), scenario_to_json(b).dump());
  const PlantModel plant;
  double max_dev = 0.0;
  for (int k = 0; k <= 60000; ++k) {
    const double t = 1e-3 * k;
    const Eigen::Vector3d v = a.external_load(t, plant).wind_W_mps;
    max_dev = std::max(max_dev, (v - w.mean_W_mps).cwiseAbs().maxCoeff());
    ASSERT_TRUE(a.external_load(t, plant).force_W_N.isZero());
  }
  EXPECT_LE(max_dev, 1.5 + 1e-12);
  EXPECT_GT(max_dev, 1.49);
}

// The paper problem with absolute paths, as text whose first key is `first_key_text`.
std::string paper_problem_with(const std::string& first_key_text) {
  return "{" + first_key_text + test::paper_problem_json().dump(2).substr(1);
}

// The problem loader reads through the strict parse (tests/core/test_strict_json.cc).
TEST(StrictJson, TheProblemLoaderRefusesDuplicatesDepthAndOverflow) {
  const std::string ok = test::write_temp_file("ok.json", paper_problem_with(""));
  EXPECT_NO_THROW(load_problem(ok));
  const std::string dup = test::write_temp_file("dup.json", paper_problem_with("\"name\": \"first\",\n"));
  QUADTUNE_EXPECT_INPUT_ERROR([&] { load_problem(dup); }, dup + ": /name: duplicate key \"name\"",
                              "first at line 1, column 2");
  QUADTUNE_EXPECT_INPUT_ERROR([&] { load_tunable_problem(dup); }, dup + ": /name: duplicate key");
  const std::string deep = test::write_temp_file("deep.json", paper_problem_with("\"x\": " + test::nested_arrays(100000) + ",\n"));
  QUADTUNE_EXPECT_INPUT_ERROR([&] { load_problem(deep); }, deep + ": /x/0/0", "nested deeper than 64");
  json j = json::parse(paper_problem_with(""));
  std::string text = j.dump(2);
  const std::string key = "\"duration_s\": ";
  const std::size_t at = text.find(key);
  ASSERT_NE(at, std::string::npos);
  text.replace(at + key.size(), text.find_first_of(",\n}", at + key.size()) - at - key.size(), "1e400");
  const std::string big = test::write_temp_file("big.json", text);
  QUADTUNE_EXPECT_INPUT_ERROR([&] { load_problem(big); }, big + ": /flight/duration_s: number 1e400");
  const std::string dir = test::temp_path("a_directory.json");
  std::filesystem::create_directories(dir);
  QUADTUNE_EXPECT_INPUT_ERROR([&] { load_problem(dir); }, dir + ": is a directory");
}

}  // namespace
}  // namespace quadtune
