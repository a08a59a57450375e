#pragma once
// The physical parameters of one quadrotor, as one type for the three places that need them: an
// airframe file (plant/airframe.hpp), the nominal vehicle a gain set was made for (runtime/gains.hpp)
// and the simulated plant (plant/quadrotor_dynamics.hpp). SI units (docs/plant.md). Derived
// values (weight, hover rotor speed, c*) are computed here and nowhere else.
#include <Eigen/Core>
#include <cmath>
#include <string>

#include "quadtune/core/rotor_layout.hpp"

namespace quadtune {

struct VehicleParameters {
  std::string name;  // the airframe's name
  double mass_kg = 0.0;
  Eigen::Vector3d inertia_kgm2 = Eigen::Vector3d::Zero();  // diag(Ix, Iy, Iz), principal axes = body axes
  double gravity_mps2 = 9.81;

  RotorGeometry rotors;
  double thrust_coefficient = 0.0;  // b: T_i = eta_i b Omega_i^2   [N/(rad/s)^2]
  double torque_coefficient = 0.0;  // k: Q_i = eta_i k Omega_i^2   [N m/(rad/s)^2]
  double rotor_speed_min_radps = 0.0;
  double rotor_speed_max_radps = 0.0;

  // m g [N].
  double weight_N() const { return mass_kg * gravity_mps2; }
  // Rotor speed at which four healthy rotors carry the weight: sqrt(m g / (4 b)).
  double hover_rotor_speed_radps() const { return std::sqrt(weight_N() / (4.0 * thrust_coefficient)); }
  // Total thrust at the maximum rotor speed over the weight.
  double thrust_to_weight() const {
    return 4.0 * thrust_coefficient * rotor_speed_max_radps * rotor_speed_max_radps / weight_N();
  }
  // c* = 1/g of each inner channel (docs/controller.md §1, paper eq. 12): [m, Ix, Iy, Iz].
  Eigen::Vector4d nominal_c() const { return Eigen::Vector4d(mass_kg, inertia_kgm2(0), inertia_kgm2(1), inertia_kgm2(2)); }
};

}  // namespace quadtune
