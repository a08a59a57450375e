#pragma once
// Hand-chosen starting gains for any airframe: a documented rule of thumb, scaled by the
// airframe's nominal mass and inertia so that each channel gets the same closed-loop shape
// (docs/commands.md §8). These are what flies before any tuning.
#include "quadtune/plant/airframe.hpp"
#include "quadtune/runtime/gains.hpp"

namespace quadtune {

VehicleParameters nominal_vehicle(const Airframe& airframe);

GainSet starting_gain_set(const Airframe& airframe, ControllerType type, FlightMode mode, double control_rate_hz);

}  // namespace quadtune
