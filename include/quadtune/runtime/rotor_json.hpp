#pragma once
// The rotor block shared by airframe files and gain sets' nominal vehicle: layout, arm, spins,
// coefficients and speed limits, with the same rules in both (part of the runtime library).
#include "quadtune/core/strict_json.hpp"
#include "quadtune/core/vehicle.hpp"

namespace quadtune {

// Reads the common keys of a "rotors" object; the caller reads its own extra keys and finish()es.
void read_rotor_parameters(JsonReader& rotors, VehicleParameters& vehicle);

}  // namespace quadtune
