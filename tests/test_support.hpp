#pragma once
// Helpers shared by the tests: shipped file paths and small synthetic airframes whose physics is
// easy to reason about.
#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <string>

#include "quadtune/core/strict_json.hpp"
#include "quadtune/plant/quadrotor_dynamics.hpp"

namespace quadtune::test {

// The checkout (tests/source_dir.cc) and a path in it.
const char* source_dir();
inline std::string source_path(const std::string& relative) { return std::string(source_dir()) + "/" + relative; }

// A path in the test temporary directory unique to the running test and process (ctest runs the
// tests of one binary in parallel processes, and two checkouts may run the same test at once):
// <TempDir>/<test name>_<pid>_<name>.
inline std::string temp_path(const std::string& name) {
  return testing::TempDir() + "/" + testing::UnitTest::GetInstance()->current_test_info()->name() + "_" +
         std::to_string(::getpid()) + "_" + name;
}

// problems/paper.json with its airframe and gain-set paths made absolute, so that an edited copy
// loads from anywhere.
inline nlohmann::json paper_problem_json() {
  nlohmann::json j = JsonReader::parse_file(source_path("problems/paper.json"));
  j["airframe"] = source_path("problems/airframes/paper.json");
  j["gain_set"] = source_path("problems/gainsets/paper_nntsmc.json");
  return j;
}

// JSON text of `depth` nested empty arrays: "[[...]]".
inline std::string nested_arrays(std::size_t depth) { return std::string(depth, '[') + std::string(depth, ']'); }

// Writes `text` (bytes, as given) to temp_path(name) and returns the path.
inline std::string write_temp_file(const std::string& name, const std::string& text) {
  const std::string path = temp_path(name);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  out.close();
  EXPECT_TRUE(out) << "cannot write " << path;
  return path;
}

// The message of the InputError that `f` throws, less `prefix` where it begins with it (the path of
// a file the test wrote), or "accepted" if it throws none: EXPECT_EQ(rejection(...), "<message>").
template <class F>
std::string rejection(F&& f, const std::string& prefix = "") {
  try {
    f();
  } catch (const InputError& e) {
    const std::string message = e.what();
    return message.rfind(prefix, 0) == 0 ? message.substr(prefix.size()) : message;
  }
  return "accepted";
}

// The message of the InputError that `f` throws, or "" (with a test failure) if it throws none.
template <class F>
std::string input_error_message(F&& f) {
  const std::string message = rejection(f);
  if (message != "accepted") return message;
  ADD_FAILURE() << "expected an InputError, none was thrown";
  return "";
}

// Expects `f` to throw an InputError whose message contains every one of `parts`.
#define QUADTUNE_EXPECT_INPUT_ERROR(f, ...)                                               \
  do {                                                                                   \
    const std::string quadtune_message_ = ::quadtune::test::input_error_message(f);      \
    for (const std::string& quadtune_part_ : std::initializer_list<std::string>{__VA_ARGS__}) \
      EXPECT_NE(quadtune_message_.find(quadtune_part_), std::string::npos)              \
          << "message: " << quadtune_message_ << "\nmissing: " << quadtune_part_;        \
  } while (false)

// A 1.2 kg quadrotor with distinct principal moments, so gyroscopic terms are not trivially zero.
inline Airframe synthetic_airframe(RotorLayout layout = RotorLayout::x, double motor_time_constant_s = 0.02) {
  Airframe a;
  a.name = "synthetic";
  a.mass_kg = 1.2;
  a.inertia_kgm2 = Eigen::Vector3d(0.011, 0.015, 0.021);
  a.gravity_mps2 = 9.81;
  a.rotors.layout = layout;
  a.rotors.arm_m = 0.2;
  a.rotors.spin = layout == RotorLayout::plus
                      ? std::array<RotorSpin, 4>{RotorSpin::cw, RotorSpin::ccw, RotorSpin::cw, RotorSpin::ccw}
                      : std::array<RotorSpin, 4>{RotorSpin::ccw, RotorSpin::ccw, RotorSpin::cw, RotorSpin::cw};
  a.thrust_coefficient = 6e-6;
  a.torque_coefficient = 1e-7;
  a.rotor_speed_min_radps = 0.0;
  a.rotor_speed_max_radps = 1200.0;
  a.motor_time_constant_s = motor_time_constant_s;
  return a;
}

}  // namespace quadtune::test
