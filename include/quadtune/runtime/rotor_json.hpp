#pragma once
// The rotor block shared by airframe files and gain sets' nominal vehicle: layout, arm, spins,
// coefficients and speed limits, with the same rules in both (part of the runtime library).
#include "quadtune/core/json_format.hpp"
#include "quadtune/core/strict_json.hpp"
#include "quadtune/core/vehicle.hpp"

namespace quadtune {

// The common keys of a "rotors" object (core/json_format.hpp); the caller adds its own.
ObjectFormat rotor_format(const std::string& description, const std::string& name);

// Reads the common keys of a "rotors" object with a reader bound to a format made from
// rotor_format(); the caller reads its own extra keys and finish()es.
void read_rotor_parameters(JsonReader& rotors, VehicleParameters& vehicle);

}  // namespace quadtune
