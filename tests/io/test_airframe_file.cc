// Airframe files: the shipped ones load and make physical sense; every rejection rule names the
// file, the JSON path, the value and the rule.
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>

#include "quadtune/io/airframe_file.hpp"
#include "quadtune/core/strict_json.hpp"
#include "test_support.hpp"

namespace quadtune {
namespace {

using nlohmann::json;

TEST(AirframeFile, ShippedAirframesLoadAndCanHover) {
  for (const char* name : {"paper", "crazyflie2", "hummingbird", "x500"}) {
    const Airframe a = load_airframe(test::source_path(std::string("problems/airframes/") + name + ".json"));
    EXPECT_EQ(a.name, name);
    EXPECT_FALSE(a.sources.empty());
    EXPECT_GT(a.thrust_to_weight(), 1.2) << name;
    EXPECT_LT(a.hover_rotor_speed_radps(), a.rotor_speed_max_radps) << name;
  }
  const Airframe paper = load_airframe(test::source_path("problems/airframes/paper.json"));
  EXPECT_DOUBLE_EQ(paper.gravity_mps2, 9.8);
  EXPECT_NEAR(paper.hover_rotor_speed_radps(), 4.9497, 1e-4);  // sqrt(1 * 9.8 / 0.4)
  EXPECT_EQ(paper.rotors.layout, RotorLayout::plus);
}

json paper_json() { return JsonReader::parse_file(test::source_path("problems/airframes/paper.json")); }

std::string rejection(const std::function<void(json&)>& edit) {
  json j = paper_json();
  edit(j);
  return test::rejection([&] { read_airframe(j, "edited.json"); });
}

TEST(AirframeFile, RejectsUnknownKeys) {
  EXPECT_EQ(rejection([](json& j) { j["mass_kgg"] = 1.0; }),
            "edited.json: /mass_kgg: unknown key (check its spelling against the format's schema)");
  EXPECT_EQ(rejection([](json& j) { j["rotors"]["tau"] = 0.1; }),
            "edited.json: /rotors/tau: unknown key (check its spelling against the format's schema)");
}

TEST(AirframeFile, RejectsMissingKeys) {
  EXPECT_EQ(rejection([](json& j) { j.erase("gravity_mps2"); }), "edited.json: /gravity_mps2: missing required key");
  EXPECT_EQ(rejection([](json& j) { j["rotors"].erase("arm_m"); }), "edited.json: /rotors/arm_m: missing required key");
  EXPECT_EQ(rejection([](json& j) { j["aerodynamics"].erase("rotor_hub_height_m"); }),
            "edited.json: /aerodynamics/rotor_hub_height_m: missing required key");
  EXPECT_EQ(rejection([](json& j) { j.erase("aerodynamics"); }), "edited.json: /aerodynamics: missing required key");
}

TEST(AirframeFile, RejectsWrongTypes) {
  EXPECT_EQ(rejection([](json& j) { j["mass_kg"] = "1"; }), "edited.json: /mass_kg: must be a number, got string \"1\"");
  EXPECT_EQ(rejection([](json& j) { j["inertia_kgm2"] = 0.01; }),
            "edited.json: /inertia_kgm2: must be an array of numbers, got number");
  EXPECT_EQ(rejection([](json& j) { j["version"] = 1.5; }),
            "edited.json: /version: must be an integer, got number 1.5");
}

TEST(AirframeFile, RejectsValuesOutOfRange) {
  EXPECT_EQ(rejection([](json& j) { j["mass_kg"] = -1.0; }),
            "edited.json: /mass_kg: value -1 is out of range: must be in (0, 1000]");
  EXPECT_EQ(rejection([](json& j) { j["inertia_kgm2"][2] = 0.0; }),
            "edited.json: /inertia_kgm2/2: value 0 is out of range: must be in (0, 100]");
  EXPECT_EQ(rejection([](json& j) { j["rotors"]["motor_time_constant_s"] = -0.01; }),
            "edited.json: /rotors/motor_time_constant_s: value -0.01 is out of range: must be in [0, 1]");
  EXPECT_EQ(rejection([](json& j) { j["aerodynamics"]["rotor_drag_kg_per_rad"] = -1e-5; }),
            "edited.json: /aerodynamics/rotor_drag_kg_per_rad: value -1e-05 is out of range: must be in [0, 1]");
  EXPECT_EQ(rejection([](json& j) { j["aerodynamics"]["parasitic_drag_kg_per_m"][2] = 101.0; }),
            "edited.json: /aerodynamics/parasitic_drag_kg_per_m/2: value 101 is out of range: must be in [0, 100]");
  EXPECT_EQ(rejection([](json& j) { j["version"] = 2; }),
            "edited.json: /version: value 2 is out of range: must be an integer in [1, 1]");
  EXPECT_EQ(rejection([](json& j) { j["rotors"]["layout"] = "hexa"; }),
            "edited.json: /rotors/layout: value \"hexa\" is not allowed: must be one of \"plus\", \"x\"");
  EXPECT_EQ(rejection([](json& j) { j["inertia_kgm2"] = {0.001, 0.001, 0.01}; }),
            "edited.json: /inertia_kgm2: principal moments must satisfy the triangle inequality of a rigid body "
            "(each at most the sum of the other two)");
  EXPECT_EQ(rejection([](json& j) { j["rotors"]["speed_min_radps"] = 30.0; }),
            "edited.json: /rotors/speed_max_radps: must be greater than speed_min_radps");
  EXPECT_EQ(rejection([](json& j) { j["rotors"]["speed_max_radps"] = 4.0; }),
            "edited.json: /rotors/speed_max_radps: cannot hover: thrust-to-weight ratio 4 b Omega_max^2 / (m g) = "
            "0.6530612245 must be greater than 1");
}

TEST(AirframeFile, RejectsSpinsWithoutYawAuthority) {
  EXPECT_EQ(rejection([](json& j) { j["rotors"]["spin"] = {"cw", "cw", "ccw", "ccw"}; }),
            "edited.json: /rotors/spin: opposite rotors (1 and 3) must spin the same way, and the two pairs opposite ways");
  EXPECT_EQ(rejection([](json& j) { j["rotors"]["spin"] = {"cw", "cw", "cw", "cw"}; }),
            "edited.json: /rotors/spin: needs two \"cw\" and two \"ccw\" rotors, the pairs of opposite rotors spinning "
            "opposite ways");
  EXPECT_EQ(rejection([](json& j) { j["rotors"]["spin"] = {"cw", "ccw", "left", "ccw"}; }),
            "edited.json: /rotors/spin/2: value \"left\" must be \"cw\" or \"ccw\"");
}

TEST(AirframeFile, ReportsMissingFilesAndBadJson) {
  EXPECT_THROW(load_airframe("/nonexistent/airframe.json"), InputError);
  const std::string path = test::write_temp_file("broken_airframe.json", "{ \"mass_kg\": 1.0, ");
  try {
    load_airframe(path);
    FAIL() << "accepted broken JSON";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": not valid JSON"), std::string::npos) << e.what();
  }
}

// The airframe loader reads through the strict parse (tests/core/test_strict_json.cc).
TEST(StrictJson, TheAirframeLoaderRefusesDuplicatesAndOversizedFiles) {
  const std::string frame = read_input_file(test::source_path("problems/airframes/paper.json"));
  const std::string dup_frame = test::write_temp_file("dup_frame.json", "{\"mass_kg\": 2," + frame.substr(1));
  QUADTUNE_EXPECT_INPUT_ERROR([&] { load_airframe(dup_frame); }, dup_frame + ": /mass_kg: duplicate key \"mass_kg\"");
  const std::string huge = test::write_temp_file("huge.json", "[]");
  std::filesystem::resize_file(huge, kMaxInputFileBytes + (1 << 20));  // sparse: nothing written
  QUADTUNE_EXPECT_INPUT_ERROR([&] { load_airframe(huge); }, huge + ": the file is 17 MiB");
  std::filesystem::remove(huge);
}

}  // namespace
}  // namespace quadtune
