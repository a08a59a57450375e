#pragma once
// Helpers shared by the tests: shipped file paths and small synthetic airframes whose physics is
// easy to reason about.
#include <string>

#include "quadtune/plant/quadrotor_dynamics.hpp"

namespace quadtune::test {

inline std::string source_path(const std::string& relative) { return std::string(QUADTUNE_SOURCE_DIR) + "/" + relative; }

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
