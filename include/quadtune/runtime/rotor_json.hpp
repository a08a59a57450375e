#pragma once
// The rotor block shared by airframe files and gain sets' nominal vehicle: layout, arm, spins,
// coefficients and speed limits, with the same rules in both (part of the runtime library).
#include "quadtune/core/strict_json.hpp"
#include "quadtune/core/rotor_layout.hpp"

namespace quadtune {

struct RotorParameters {
  RotorGeometry geometry;
  double thrust_coefficient = 0.0;  // b [N/(rad/s)^2]
  double torque_coefficient = 0.0;  // k [N m/(rad/s)^2]
  double speed_min_radps = 0.0;
  double speed_max_radps = 0.0;
};

// Reads the common keys of a "rotors" object; the caller reads its own extra keys and finish()es.
RotorParameters read_rotor_parameters(JsonReader& rotors);

}  // namespace quadtune
