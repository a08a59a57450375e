// Problem files: the shipped ones load with their sections, and the validation section and the
// wind disturbance are read strictly.
#include <gtest/gtest.h>

#include <fstream>
#include <functional>

#include "quadtune/io/problem_file.hpp"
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
  json j = JsonReader::parse_file(test::source_path("problems/paper.json"));
  j["airframe"] = test::source_path("problems/airframes/paper.json");
  j["gain_set"] = test::source_path("problems/gainsets/paper_nntsmc.json");
  edit(j);
  // One file per test and call: ctest runs the tests of this binary in parallel processes.
  static int calls = 0;
  const std::string path = testing::TempDir() + "/edited_problem_" +
                           testing::UnitTest::GetInstance()->current_test_info()->name() + "_" +
                           std::to_string(++calls) + ".json";
  std::ofstream(path) << j.dump(2);
  try {
    load_problem(path);
  } catch (const InputError& e) {
    return std::string(e.what()).substr(path.size());
  }
  return "accepted";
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

}  // namespace
}  // namespace quadtune
