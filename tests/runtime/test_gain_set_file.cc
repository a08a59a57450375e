// Gain-set files: the canonical writer and the strict reader round-trip every controller type and
// mode byte for byte, a flight from a loaded file is bitwise the flight from the in-memory gains,
// and every rejection rule names the file, the JSON path, the value and the rule.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <functional>
#include <string>
#include <vector>

#include "quadtune/runtime/gain_set_file.hpp"
#include "quadtune/core/strict_json.hpp"
#include "test_flights.hpp"

namespace quadtune {
namespace {

using nlohmann::json;

constexpr ControllerType kTypes[] = {ControllerType::nntsmc, ControllerType::smc, ControllerType::annc,
                                     ControllerType::pid, ControllerType::se3};
constexpr FlightMode kModes[] = {FlightMode::attitude, FlightMode::position};

TEST(GainSetFile, WriteReadWriteGivesTheSameBytes) {
  for (const char* airframe : {"paper", "x500", "crazyflie2", "hummingbird"}) {
    const Airframe a = test::shipped_airframe(airframe);
    for (ControllerType type : kTypes)
      for (FlightMode mode : kModes)
        for (double rate : {1000.0, 400.0}) {
          if (!flies_in_mode(type, mode)) continue;  // se3: position only
          GainSet set = starting_gain_set(a, type, mode, rate);
          set.provenance.problem_sha256 = "0123abcd";
          const std::string text = gain_set_to_string(set);
          const GainSet loaded = read_gain_set(json::parse(text), "memory.json");
          EXPECT_EQ(gain_set_to_string(loaded), text) << airframe << " " << to_string(type) << " " << to_string(mode);
          // and the values themselves survive, not just the text
          EXPECT_EQ(loaded.type, type);
          EXPECT_EQ(loaded.mode, mode);
          EXPECT_EQ(loaded.control_rate_hz, rate);
          for (std::size_t i = 0; i < 4; ++i)
            for (std::size_t k = 0; k < channel_gain_table(type, i).size(); ++k)
              EXPECT_EQ(loaded.gains.channel[i](static_cast<int>(k)), set.gains.channel[i](static_cast<int>(k)));
          if (mode == FlightMode::position) {
            EXPECT_EQ(loaded.gains.outer, set.gains.outer);
          }
          EXPECT_EQ(loaded.nominal.mass_kg, set.nominal.mass_kg);
          EXPECT_EQ(loaded.nominal.inertia_kgm2, set.nominal.inertia_kgm2);
          EXPECT_EQ(loaded.nominal.rotors.spin, set.nominal.rotors.spin);
          EXPECT_EQ(loaded.provenance.note, set.provenance.note);
        }
  }
}

TEST(GainSetFile, NonDefaultStructureRoundTrips) {
  GainSet set = starting_gain_set(test::shipped_airframe("x500"), ControllerType::nntsmc, FlightMode::position, 500.0);
  set.structure.surface = SurfaceForm::tsm;
  set.structure.switching = SwitchingFunction::tanh;
  set.structure.adaptation = SwitchingAdaptation::paper;
  set.structure.leakage_target = LeakageTarget::zero;
  set.structure.rbf_grid_x = 5;
  set.structure.rbf_grid_v = 1;
  set.structure.constant_neuron = false;
  set.structure.power_smoothing = 1e-3;
  set.structure.tilt_cos_floor = 0.3;
  set.gains.channel[1](nntsmc_gain::beta) = 0.1 + 0.2;  // not short in decimal
  const std::string text = gain_set_to_string(set);
  const GainSet loaded = read_gain_set(json::parse(text), "memory.json");
  EXPECT_EQ(gain_set_to_string(loaded), text);
  EXPECT_EQ(loaded.structure.surface, SurfaceForm::tsm);
  EXPECT_EQ(loaded.structure.switching, SwitchingFunction::tanh);
  EXPECT_EQ(loaded.structure.adaptation, SwitchingAdaptation::paper);
  EXPECT_EQ(loaded.structure.leakage_target, LeakageTarget::zero);
  EXPECT_EQ(loaded.structure.rbf_grid_x, 5);
  EXPECT_EQ(loaded.structure.rbf_grid_v, 1);
  EXPECT_FALSE(loaded.structure.constant_neuron);
  EXPECT_EQ(loaded.structure.power_smoothing, 1e-3);
  EXPECT_EQ(loaded.structure.tilt_cos_floor, 0.3);
  EXPECT_EQ(loaded.gains.channel[1](nntsmc_gain::beta), 0.1 + 0.2);
}

TEST(GainSetFile, ShippedGainSetsLoadAndAreCanonical) {
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(test::source_path("problems/gainsets"))) {
    if (entry.path().extension() != ".json") continue;
    ++count;
    const std::string path = entry.path().string();
    std::ifstream in(path);
    std::stringstream bytes;
    bytes << in.rdbuf();
    try {
      const GainSet set = load_gain_set(path);
      EXPECT_EQ(gain_set_to_string(set), bytes.str()) << path << " is not in the canonical form";
    } catch (const InputError& e) {
      ADD_FAILURE() << e.what();
    }
  }
  EXPECT_GT(count, 0);
}

TEST(GainSetFile, TuningRecordRoundTrips) {
  // A tuned set carries its tuning record; its keys in the tuner's order (not alphabetical).
  GainSet set = starting_gain_set(test::shipped_airframe("paper"), ControllerType::nntsmc, FlightMode::attitude, 1000.0);
  set.provenance.tuning_json = R"({"optimizer":"nlopt","seed":42,"cost":{"value":0.125,"evaluations":300}})";
  const std::string text = gain_set_to_string(set);
  const GainSet loaded = read_gain_set(json::parse(text), "memory.json");
  const std::string again = gain_set_to_string(loaded);
  auto tuning_part = [](const std::string& s) { return s.substr(s.find("\"tuning\"")); };
  EXPECT_EQ(tuning_part(again), tuning_part(text));  // the differing part only, for a short message
  EXPECT_TRUE(again == text);
  EXPECT_EQ(json::parse(loaded.provenance.tuning_json), json::parse(set.provenance.tuning_json));
}

void expect_identical(const FlightRecord& a, const FlightRecord& b) {
  ASSERT_EQ(a.size(), b.size());
  ASSERT_GT(a.size(), 1000u);
  for (std::size_t k = 0; k < a.size(); ++k) {
    ASSERT_EQ(a.time_s[k], b.time_s[k]);
    for (int i = 0; i < kStateSize; ++i) ASSERT_EQ(a.state[k](i), b.state[k](i)) << "tick " << k << " state " << i;
    ASSERT_EQ(a.rotor_command[k], b.rotor_command[k]) << "tick " << k;
    ASSERT_EQ(a.virtual_input[k], b.virtual_input[k]) << "tick " << k;
  }
  EXPECT_EQ(a.outcome.crashed, b.outcome.crashed);
  EXPECT_EQ(a.outcome.ticks, b.outcome.ticks);
}

TEST(GainSetFile, FlightFromTheLoadedFileIsBitwiseTheInMemoryFlight) {
  const Airframe paper = test::shipped_airframe("paper");
  const ChannelReference attitude_ref({test::sines(1.0), test::sines(0.2), test::sines(0.2), test::sines(0.5)});
  const ChannelReference position_ref({test::sines(1.0), test::sines(1.0, 0.5), test::sines(0.5), HoldSignal{0.3}});
  const Scenario scenario = test::paper_scenario(3);
  for (ControllerType type : kTypes)
    for (FlightMode mode : kModes) {
      if (!flies_in_mode(type, mode)) continue;
      GainSet set = starting_gain_set(paper, type, mode, 1000.0);
      // Values with long decimal expansions, so that a lossy writer would show.
      for (auto& channel : set.gains.channel) channel *= 1.0 + 1.0 / 3.0 * 1e-3;
      const std::string path =
          test::write_temp_file(std::string(to_string(type)) + "_" + to_string(mode) + ".json", gain_set_to_string(set));
      const GainSet loaded = load_gain_set(path);
      const Reference& reference = mode == FlightMode::attitude ? static_cast<const Reference&>(attitude_ref)
                                                                : static_cast<const Reference&>(position_ref);
      const auto from_memory = test::fly(paper, set, reference, scenario, 3.0);
      const auto from_file = test::fly(paper, loaded, reference, scenario, 3.0);
      SCOPED_TRACE(std::string(to_string(type)) + " " + to_string(mode));
      std::printf("%s %s: %zu ticks, crashed %d\n", to_string(type), to_string(mode), from_memory.record.size(),
                  from_memory.record.outcome.crashed);
      expect_identical(from_memory.record, from_file.record);
    }
}

// ---- rejection rules -----------------------------------------------------------------------------

json base_json(ControllerType type = ControllerType::nntsmc, FlightMode mode = FlightMode::attitude) {
  const GainSet set = starting_gain_set(test::shipped_airframe("paper"), type, mode, 1000.0);
  return json::parse(gain_set_to_string(set));
}

std::string rejection(const std::function<void(json&)>& edit, ControllerType type = ControllerType::nntsmc,
                      FlightMode mode = FlightMode::attitude) {
  json j = base_json(type, mode);
  edit(j);
  return test::rejection([&] { read_gain_set(j, "edited.json"); });
}

TEST(GainSetFileRejects, NothingInTheUneditedFiles) {
  for (ControllerType type : kTypes)
    for (FlightMode mode : kModes)
      if (flies_in_mode(type, mode)) {
        EXPECT_EQ(rejection([](json&) {}, type, mode), "accepted");
      }
}

TEST(GainSetFileRejects, Se3InAttitudeModeAndKeysOfOtherControllers) {
  // se3 flies position mode only (docs/controller.md §8.1): the mode is refused by name.
  EXPECT_EQ(rejection([](json& j) { j["mode"] = "attitude"; j.erase("outer_loop"); }, ControllerType::se3,
                      FlightMode::position),
            "edited.json: /mode: value \"attitude\": controller \"se3\" flies position mode only (it needs the "
            "position reference; docs/controller.md §8.1)");
  const std::string rule = ": unknown key (check its spelling against the format's schema)";
  EXPECT_EQ(rejection([](json& j) { j["structure"]["tilt_cos_floor"] = 0.5; }, ControllerType::se3, FlightMode::position),
            "edited.json: /structure/tilt_cos_floor" + rule);
  EXPECT_EQ(rejection([](json& j) { j["channels"]["z"]["k_R"] = 1.0; }, ControllerType::se3, FlightMode::position),
            "edited.json: /channels/z/k_R" + rule);
  EXPECT_EQ(rejection([](json& j) { j["outer_loop"]["kp"] = 1.0; }, ControllerType::se3, FlightMode::position),
            "edited.json: /outer_loop/kp" + rule);
  EXPECT_NE(rejection([](json& j) { j["channels"]["roll"]["k_Omega"] = 0.0; }, ControllerType::se3, FlightMode::position),
            "accepted");
  QUADTUNE_EXPECT_INPUT_ERROR(
      [] { starting_gain_set(test::shipped_airframe("x500"), ControllerType::se3, FlightMode::attitude, 1000.0); },
      "se3 flies position mode only");
}

TEST(GainSetFileRejects, UnknownKeys) {
  const std::string rule = ": unknown key (check its spelling against the format's schema)";
  EXPECT_EQ(rejection([](json& j) { j["colour"] = "red"; }), "edited.json: /colour" + rule);
  EXPECT_EQ(rejection([](json& j) { j["structure"]["surfce"] = "ntsm"; }), "edited.json: /structure/surfce" + rule);
  EXPECT_EQ(rejection([](json& j) { j["channels"]["roll"]["betta"] = 1.0; }),
            "edited.json: /channels/roll/betta" + rule);
  EXPECT_EQ(rejection([](json& j) { j["channels"]["thrust"] = j["channels"]["z"]; }),
            "edited.json: /channels/thrust" + rule);
  EXPECT_EQ(rejection([](json& j) { j["nominal_vehicle"]["rotors"]["tau"] = 0.1; }),
            "edited.json: /nominal_vehicle/rotors/tau" + rule);
  EXPECT_EQ(rejection([](json& j) { j["outer_loop"]["ki"] = 0.1; }, ControllerType::nntsmc, FlightMode::position),
            "edited.json: /outer_loop/ki" + rule);
  EXPECT_EQ(rejection([](json& j) { j["provenance"]["author"] = "me"; }), "edited.json: /provenance/author" + rule);
  // A gain of another controller type is unknown in this one.
  EXPECT_EQ(rejection([](json& j) { j["channels"]["z"]["beta"] = 3.0; }, ControllerType::smc),
            "edited.json: /channels/z/beta" + rule);
  EXPECT_EQ(rejection([](json& j) { j["structure"]["surface"] = "ntsm"; }, ControllerType::pid),
            "edited.json: /structure/surface" + rule);
}

TEST(GainSetFileRejects, MissingKeys) {
  EXPECT_EQ(rejection([](json& j) { j.erase("control_rate_hz"); }), "edited.json: /control_rate_hz: missing required key");
  EXPECT_EQ(rejection([](json& j) { j["structure"].erase("switching"); }),
            "edited.json: /structure/switching: missing required key");
  EXPECT_EQ(rejection([](json& j) { j["channels"]["pitch"].erase("lambda"); }),
            "edited.json: /channels/pitch/lambda: missing required key");
  EXPECT_EQ(rejection([](json& j) { j["channels"].erase("yaw"); }), "edited.json: /channels/yaw: missing required key");
  EXPECT_EQ(rejection([](json& j) { j["nominal_vehicle"].erase("mass_kg"); }),
            "edited.json: /nominal_vehicle/mass_kg: missing required key");
  EXPECT_EQ(rejection([](json& j) { j["provenance"].erase("note"); }), "edited.json: /provenance/note: missing required key");
  EXPECT_EQ(rejection([](json& j) { j["channels"]["z"].erase("kp"); }, ControllerType::pid),
            "edited.json: /channels/z/kp: missing required key");
}

TEST(GainSetFileRejects, WrongTypes) {
  EXPECT_EQ(rejection([](json& j) { j["channels"]["z"]["beta"] = "3"; }),
            "edited.json: /channels/z/beta: must be a number, got string \"3\"");
  EXPECT_EQ(rejection([](json& j) { j["structure"]["constant_neuron"] = 1; }),
            "edited.json: /structure/constant_neuron: must be true or false, got number 1");
  EXPECT_EQ(rejection([](json& j) { j["structure"]["rbf_grid"] = 3; }),
            "edited.json: /structure/rbf_grid: must be an array of integers, got number");
  EXPECT_EQ(rejection([](json& j) { j["channels"]["z"] = json::array({1.0}); }),
            "edited.json: /channels/z: must be a JSON object, got array");
  EXPECT_EQ(rejection([](json& j) { j["version"] = 1.0; }), "edited.json: /version: must be an integer, got number 1");
  EXPECT_EQ(rejection([](json& j) { j["mode"] = 0; }), "edited.json: /mode: must be a string, got number 0");
}

TEST(GainSetFileRejects, TuningRecordThatIsNotAnObject) {
  EXPECT_EQ(rejection([](json& j) { j["provenance"]["tuning"] = "tuned"; }),
            "edited.json: /provenance/tuning: value \"tuned\" must be null (hand-chosen gains) or the tuning record object");
  EXPECT_EQ(rejection([](json& j) { j["provenance"].erase("tuning"); }),
            "edited.json: /provenance/tuning: missing required key");
}

TEST(GainSetFileRejects, FormatAndVersion) {
  EXPECT_EQ(rejection([](json& j) { j["format"] = "quadtune.airframe"; }),
            "edited.json: /format: value \"quadtune.airframe\" must be \"quadtune.gainset\"");
  EXPECT_EQ(rejection([](json& j) { j["version"] = 2; }),
            "edited.json: /version: value 2 is out of range: must be an integer in [1, 1]");
}

TEST(GainSetFileRejects, LambdaMustBePositive) {
  EXPECT_EQ(rejection([](json& j) { j["channels"]["z"]["lambda"] = 0.0; }),
            "edited.json: /channels/z/lambda: value 0 is out of range: must be in (0, 10]");
  EXPECT_EQ(rejection([](json& j) { j["channels"]["yaw"]["lambda"] = -0.01; }),
            "edited.json: /channels/yaw/lambda: value -0.01 is out of range: must be in (0, 10]");
}

TEST(GainSetFileRejects, ExponentOutsideTheOpenInterval) {
  const std::string rule = " is out of range: must be in (0.5, 1)";
  EXPECT_EQ(rejection([](json& j) { j["channels"]["z"]["exponent"] = 0.5; }),
            "edited.json: /channels/z/exponent: value 0.5" + rule);
  EXPECT_EQ(rejection([](json& j) { j["channels"]["z"]["exponent"] = 0.3; }),
            "edited.json: /channels/z/exponent: value 0.3" + rule);
  EXPECT_EQ(rejection([](json& j) { j["channels"]["roll"]["exponent"] = 1.0; }),
            "edited.json: /channels/roll/exponent: value 1" + rule);
  EXPECT_EQ(rejection([](json& j) { j["channels"]["roll"]["exponent"] = 9.0 / 7.0; }),
            "edited.json: /channels/roll/exponent: value 1.285714286" + rule);
  // just inside both ends is accepted
  EXPECT_EQ(rejection([](json& j) { j["channels"]["z"]["exponent"] = 0.5000001; }), "accepted");
  EXPECT_EQ(rejection([](json& j) { j["channels"]["z"]["exponent"] = 0.9999999; }), "accepted");
}

TEST(GainSetFileRejects, GammaTimesDtAtOrAboveTwo) {
  // 1 kHz: dt = 1 ms; the starting sigma is 0.01, and the rule is Gamma dt (1 + sigma) < 2.
  EXPECT_EQ(rejection([](json& j) { j["channels"]["z"]["Gamma"] = 2500.0; }),
            "edited.json: /channels/z/Gamma: value 2500 gives Gamma * dt * (1 + sigma) = 2.525: must be < 2, or the "
            "update of eq. (23) is unstable at this control rate");
  EXPECT_EQ(rejection([](json& j) {
              j["channels"]["pitch"]["Gamma"] = 2000.0;
              j["channels"]["pitch"]["sigma"] = 0.0;
            }),
            "edited.json: /channels/pitch/Gamma: value 2000 gives Gamma * dt * (1 + sigma) = 2: must be < 2, or the "
            "update of eq. (23) is unstable at this control rate");
  EXPECT_EQ(rejection([](json& j) { j["channels"]["z"]["Gamma"] = 1980.0; }), "accepted");
  // Leakage counts too: Gamma = 1000 is fine with sigma = 0.01, not with sigma = 1.5.
  EXPECT_EQ(rejection([](json& j) {
              j["channels"]["yaw"]["Gamma"] = 1000.0;
              j["channels"]["yaw"]["sigma"] = 1.5;
            }),
            "edited.json: /channels/yaw/Gamma: value 1000 gives Gamma * dt * (1 + sigma) = 2.5: must be < 2, or the "
            "update of eq. (23) is unstable at this control rate");
  // The rule depends on the rate: 1000 is fine at 1 kHz, not at 400 Hz.
  EXPECT_EQ(rejection([](json& j) {
              j["control_rate_hz"] = 400.0;
              j["channels"]["z"]["Gamma"] = 1000.0;
            }),
            "edited.json: /channels/z/Gamma: value 1000 gives Gamma * dt * (1 + sigma) = 2.525: must be < 2, or the "
            "update of eq. (23) is unstable at this control rate");
  EXPECT_EQ(rejection([](json& j) { j["channels"]["roll"]["Gamma"] = 3000.0; }, ControllerType::annc),
            "edited.json: /channels/roll/Gamma: value 3000 gives Gamma * dt * (1 + sigma) = 3.03: must be < 2, or the "
            "weight update is unstable at this rate");
}

TEST(GainSetFileRejects, UnstableCommandFilter) {
  EXPECT_EQ(rejection([](json& j) { j["outer_loop"]["filter_omega"] = 900.0; }, ControllerType::nntsmc,
                      FlightMode::position),
            "edited.json: /outer_loop/filter_omega: value 900 gives omega * dt = 0.9: the command filter needs "
            "(omega dt)^2 + 4 zeta omega dt < 4 and zeta omega dt < 1 at this rate");
}

TEST(GainSetFileRejects, NetworkWithoutNeurons) {
  EXPECT_EQ(rejection([](json& j) {
              j["structure"]["rbf_grid"] = {0, 0};
              j["structure"]["constant_neuron"] = false;
            }),
            "edited.json: /structure/constant_neuron: the network needs at least one neuron: a non-empty rbf_grid or "
            "the constant neuron");
}

TEST(GainSetFileRejects, CMinMustBePositive) {
  EXPECT_EQ(rejection([](json& j) { j["channels"]["z"]["c_min"] = 0.0; }),
            "edited.json: /channels/z/c_min: value 0 is out of range: must be in (0, 10000]");
  EXPECT_EQ(rejection([](json& j) { j["channels"]["roll"]["c_min"] = -0.001; }),
            "edited.json: /channels/roll/c_min: value -0.001 is out of range: must be in (0, 10000]");
}

TEST(GainSetFileRejects, CMaxNotAboveCMin) {
  // paper z: c* = m = 1 kg, c_min = 0.3, c_max = 3
  EXPECT_EQ(rejection([](json& j) { j["channels"]["z"]["c_max"] = 0.3; }),
            "edited.json: /channels/z/c_max: value 0.3 must be greater than c_min = 0.3");
  EXPECT_EQ(rejection([](json& j) { j["channels"]["z"]["c_max"] = 0.2; }),
            "edited.json: /channels/z/c_max: value 0.2 must be greater than c_min = 0.3");
}

TEST(GainSetFileRejects, NominalCOutsideTheProjectionInterval) {
  // paper roll: c* = Ix = 0.0075
  EXPECT_EQ(rejection([](json& j) { j["channels"]["z"]["c_min"] = 1.5; }),
            "edited.json: /channels/z/c_min: value 1.5 must be <= the nominal c* = 1 (mass or inertia): c_hat starts there");
  EXPECT_EQ(rejection([](json& j) { j["channels"]["roll"]["c_max"] = 0.005; }),
            "edited.json: /channels/roll/c_max: value 0.005 must be >= the nominal c* = 0.0075 (mass or inertia): c_hat "
            "starts there");
  // at the ends of the interval is accepted
  EXPECT_EQ(rejection([](json& j) { j["channels"]["z"]["c_min"] = 1.0; }), "accepted");
  EXPECT_EQ(rejection([](json& j) { j["channels"]["z"]["c_max"] = 1.0; }), "accepted");
}

TEST(GainSetFileRejects, LMaxBelowLMin) {
  EXPECT_EQ(rejection([](json& j) {
              j["channels"]["yaw"]["L_min"] = 5.0;
              j["channels"]["yaw"]["L_max"] = 2.0;
            }),
            "edited.json: /channels/yaw/L_max: value 2 must be >= L_min = 5");
  EXPECT_EQ(rejection([](json& j) { j["channels"]["yaw"]["L_max"] = j["channels"]["yaw"]["L0"]; }), "accepted");
  EXPECT_EQ(rejection([](json& j) { j["channels"]["yaw"]["L_max"] = j["channels"]["yaw"]["L_min"]; }),
            "edited.json: /channels/yaw/L0: value 0.013 must lie in [L_min, L_max] = [0.0013, 0.0013]");
}

TEST(GainSetFileRejects, UnknownControllerAndStructureNames) {
  EXPECT_EQ(rejection([](json& j) { j["controller"] = "lqr"; }),
            "edited.json: /controller: value \"lqr\" is not allowed: must be one of \"nntsmc\", \"smc\", \"annc\", \"pid\", \"se3\"");
  EXPECT_EQ(rejection([](json& j) { j["controller"] = "NNTSMC"; }),
            "edited.json: /controller: value \"NNTSMC\" is not allowed: must be one of \"nntsmc\", \"smc\", \"annc\", "
            "\"pid\", \"se3\"");
  EXPECT_EQ(rejection([](json& j) { j["mode"] = "rate"; }),
            "edited.json: /mode: value \"rate\" is not allowed: must be one of \"attitude\", \"position\"");
  EXPECT_EQ(rejection([](json& j) { j["structure"]["switching"] = "sigmoid"; }),
            "edited.json: /structure/switching: value \"sigmoid\" is not allowed: must be one of \"sign\", \"sat\", "
            "\"tanh\"");
  EXPECT_EQ(rejection([](json& j) { j["structure"]["surface"] = "fast_tsm"; }),
            "edited.json: /structure/surface: value \"fast_tsm\" is not allowed: must be one of \"ntsm\", \"tsm\"");
}

TEST(GainSetFileRejects, OuterLoopOnlyInPositionMode) {
  EXPECT_EQ(rejection([](json& j) { j["outer_loop"] = base_json(ControllerType::nntsmc, FlightMode::position)["outer_loop"]; }),
            "edited.json: /outer_loop: only position-mode gain sets have an outer loop (mode is \"attitude\")");
  EXPECT_EQ(rejection([](json& j) { j.erase("outer_loop"); }, ControllerType::pid, FlightMode::position),
            "edited.json: /outer_loop: missing required key");
  EXPECT_EQ(rejection([](json& j) { j["outer_loop"].erase("filter_zeta"); }, ControllerType::smc, FlightMode::position),
            "edited.json: /outer_loop/filter_zeta: missing required key");
  EXPECT_EQ(rejection([](json& j) { j["outer_loop"]["tilt_max"] = 1.5; }, ControllerType::nntsmc, FlightMode::position),
            "edited.json: /outer_loop/tilt_max: value 1.5 is out of range: must be in (0, 1.2]");
  // Switching the mode of an attitude file without adding the loop:
  EXPECT_EQ(rejection([](json& j) { j["mode"] = "position"; }), "edited.json: /outer_loop: missing required key");
}

TEST(GainSetFileRejects, BadRbfGrid) {
  EXPECT_EQ(rejection([](json& j) { j["structure"]["rbf_grid"] = {2.5, 3}; }),
            "edited.json: /structure/rbf_grid/0: value 2.5 must be an integer");
  EXPECT_EQ(rejection([](json& j) { j["structure"]["rbf_grid"] = {3, 6}; }),
            "edited.json: /structure/rbf_grid/1: value 6 is out of range: must be an integer in [0, 5]");
  EXPECT_EQ(rejection([](json& j) { j["structure"]["rbf_grid"] = {-1, 3}; }),
            "edited.json: /structure/rbf_grid/0: value -1 is out of range: must be an integer in [0, 5]");
  EXPECT_EQ(rejection([](json& j) { j["structure"]["rbf_grid"] = {3, 3, 3}; }),
            "edited.json: /structure/rbf_grid: must have exactly 2 elements, got 3");
  EXPECT_EQ(rejection([](json& j) { j["structure"]["rbf_grid"] = {3, "3"}; }),
            "edited.json: /structure/rbf_grid/1: must be a number, got string \"3\"");
  EXPECT_EQ(rejection([](json& j) { j["structure"]["rbf_grid"] = {5.5, 3}; }, ControllerType::annc),
            "edited.json: /structure/rbf_grid/0: value 5.5 must be an integer");
  EXPECT_EQ(rejection([](json& j) { j["structure"]["rbf_grid"] = {5, 5}; }), "accepted");
}

TEST(GainSetFileRejects, BadSpin) {
  EXPECT_EQ(rejection([](json& j) { j["nominal_vehicle"]["rotors"]["spin"] = {"cw", "ccw", "left", "ccw"}; }),
            "edited.json: /nominal_vehicle/rotors/spin/2: value \"left\" must be \"cw\" or \"ccw\"");
  EXPECT_EQ(rejection([](json& j) { j["nominal_vehicle"]["rotors"]["spin"] = {"cw", "ccw", "cw"}; }),
            "edited.json: /nominal_vehicle/rotors/spin: must list the spin of the four rotors, got 3 entries");
  EXPECT_EQ(rejection([](json& j) { j["nominal_vehicle"]["rotors"]["spin"] = {"cw", 1, "cw", "ccw"}; }),
            "edited.json: /nominal_vehicle/rotors/spin/1: must be a string, got number");
  EXPECT_EQ(rejection([](json& j) { j["nominal_vehicle"]["rotors"]["spin"] = {"cw", "cw", "ccw", "ccw"}; }),
            "edited.json: /nominal_vehicle/rotors/spin: opposite rotors (1 and 3) must spin the same way, and the two "
            "pairs opposite ways");
  EXPECT_EQ(rejection([](json& j) { j["nominal_vehicle"]["rotors"]["spin"] = {"cw", "cw", "cw", "cw"}; }),
            "edited.json: /nominal_vehicle/rotors/spin: needs two \"cw\" and two \"ccw\" rotors, the pairs of opposite "
            "rotors spinning opposite ways");
}

TEST(GainSetFileRejects, SingularSpinOnRealAirframes) {
  // The same rule on airframes with physical coefficients (b ~ 1e-5, k ~ 1e-7: det(A) of a valid
  // x500 is ~4e-23, and a singular pattern leaves a rounding residue of ~1e-39: the rule is on the spins).
  const std::string singular =
      "edited.json: /nominal_vehicle/rotors/spin: needs two \"cw\" and two \"ccw\" rotors, the pairs of opposite "
      "rotors spinning opposite ways";
  for (const char* airframe : {"x500", "crazyflie2", "hummingbird"}) {
    const GainSet set = starting_gain_set(test::shipped_airframe(airframe), ControllerType::nntsmc,
                                          FlightMode::attitude, 1000.0);
    for (const std::vector<std::string>& spin : std::vector<std::vector<std::string>>{
             {"cw", "cw", "cw", "cw"}, {"ccw", "ccw", "ccw", "ccw"}}) {
      json j = json::parse(gain_set_to_string(set));
      j["nominal_vehicle"]["rotors"]["spin"] = spin;
      EXPECT_EQ(test::rejection([&] { read_gain_set(j, "edited.json"); }), singular) << airframe << " " << spin[0] << " x 4";
    }
  }
}

TEST(GainSetFileRejects, OtherRanges) {
  EXPECT_EQ(rejection([](json& j) { j["control_rate_hz"] = 5.0; }),
            "edited.json: /control_rate_hz: value 5 is out of range: must be in [10, 100000]");
  EXPECT_EQ(rejection([](json& j) { j["structure"]["tilt_cos_floor"] = 0.05; }),
            "edited.json: /structure/tilt_cos_floor: value 0.05 is out of range: must be in [0.1, 1]");
  EXPECT_EQ(rejection([](json& j) { j["nominal_vehicle"]["inertia_kgm2"][1] = 0.0; }),
            "edited.json: /nominal_vehicle/inertia_kgm2/1: value 0 is out of range: must be in (0, 100]");
  EXPECT_EQ(rejection([](json& j) { j["nominal_vehicle"]["rotors"]["speed_max_radps"] = 0.0; }),
            "edited.json: /nominal_vehicle/rotors/speed_max_radps: value 0 is out of range: must be in (0, 100000]");
  EXPECT_EQ(rejection([](json& j) { j["nominal_vehicle"]["rotors"]["speed_min_radps"] = 30.0; }),
            "edited.json: /nominal_vehicle/rotors/speed_max_radps: must be greater than speed_min_radps");
  EXPECT_EQ(rejection([](json& j) { j["channels"]["z"]["sigma"] = -1.0; }),
            "edited.json: /channels/z/sigma: value -1 is out of range: must be in [0, 1000]");
  EXPECT_EQ(rejection([](json& j) { j["channels"]["z"]["derivative_filter_s"] = 0.0; }, ControllerType::pid),
            "edited.json: /channels/z/derivative_filter_s: value 0 is out of range: must be in (0, 1]");
  EXPECT_EQ(rejection([](json& j) { j["channels"]["roll"]["K"] = -2.0; }, ControllerType::smc),
            "edited.json: /channels/roll/K: value -2 is out of range: must be in [0, 100000]");
}

TEST(GainSetFile, ReportsMissingFilesAndBadJson) {
  try {
    load_gain_set("/nonexistent/gains.json");
    FAIL() << "accepted a missing file";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "/nonexistent/gains.json: cannot open the file: No such file or directory");
  }
  const std::string path = test::write_temp_file("broken_gainset.json", "{ \"format\": \"quadtune.gainset\", ");
  try {
    load_gain_set(path);
    FAIL() << "accepted broken JSON";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(path + ": not valid JSON at line 1, column 33", 0), 0u) << e.what();
  }
}

// The gain-set loader reads through the strict parse (tests/core/test_strict_json.cc), and its
// messages name the key a misspelt one probably means.
TEST(StrictJson, TheGainSetLoaderRefusesDuplicatesDepthAndDevices) {
  const std::string gains = read_input_file(test::source_path("problems/gainsets/paper_nntsmc.json"));
  const std::string dup = test::write_temp_file("dup_gains.json", "{\"mode\": \"attitude\"," + gains.substr(1));
  QUADTUNE_EXPECT_INPUT_ERROR([&] { load_gain_set(dup); }, dup + ": /mode: duplicate key \"mode\"");
  std::string deep_text = gains;
  const std::string tuning = "\"tuning\": null";
  ASSERT_NE(deep_text.find(tuning), std::string::npos);
  deep_text.replace(deep_text.find(tuning), tuning.size(), "\"tuning\": {\"a\": " + test::nested_arrays(100000) + "}");
  const std::string deep = test::write_temp_file("deep_gains.json", deep_text);
  QUADTUNE_EXPECT_INPUT_ERROR([&] { load_gain_set(deep); }, deep + ": /provenance/tuning/a/0/0",
                              "nested deeper than 64");
  QUADTUNE_EXPECT_INPUT_ERROR([] { load_gain_set("/dev/zero"); }, "/dev/zero: is a character device");
}

TEST(StrictJson, AMisspeltKeyIsNamedWithTheKeyItProbablyMeans) {
  nlohmann::json j = JsonReader::parse_file(test::source_path("problems/gainsets/paper_nntsmc.json"));
  j["structure"]["tilt_cos_flor"] = j["structure"]["tilt_cos_floor"];
  j["structure"].erase("tilt_cos_floor");
  QUADTUNE_EXPECT_INPUT_ERROR([&] { read_gain_set(j, "edited.json"); },
                              "edited.json: /structure/tilt_cos_floor: missing required key (is \"tilt_cos_flor\" a misspelling of it?)");
  j = JsonReader::parse_file(test::source_path("problems/gainsets/paper_nntsmc.json"));
  j["structure"]["switching"] = "satt";
  QUADTUNE_EXPECT_INPUT_ERROR([&] { read_gain_set(j, "edited.json"); }, "did you mean \"sat\"?");
}

}  // namespace
}  // namespace quadtune
