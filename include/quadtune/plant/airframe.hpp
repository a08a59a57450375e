#pragma once
// Physical parameters of one quadrotor (docs/plant.md). Loaded from
// problems/airframes/*.json by io/airframe_file.hpp; SI units throughout.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "quadtune/core/rotor_layout.hpp"

namespace quadtune {

struct AirframeSource {
  std::string reference;   // publication or project
  std::string repository;  // owner/name, empty if not from a repository
  std::string file;
  std::string commit;
};

struct Airframe {
  std::string name;
  std::string description;
  std::vector<AirframeSource> sources;
  std::vector<std::string> assumptions;

  double mass_kg = 0.0;
  Eigen::Vector3d inertia_kgm2 = Eigen::Vector3d::Zero();  // diag(Ix, Iy, Iz), principal axes = body axes
  double gravity_mps2 = 9.81;

  RotorGeometry rotors;
  double thrust_coefficient = 0.0;  // b: T_i = eta_i b Omega_i^2   [N/(rad/s)^2]
  double torque_coefficient = 0.0;  // k: Q_i = eta_i k Omega_i^2   [N m/(rad/s)^2]
  double rotor_speed_min_radps = 0.0;
  double rotor_speed_max_radps = 0.0;
  double motor_time_constant_s = 0.0;  // tau_m; 0 means ideal motors

  Eigen::Vector3d drag_coefficient_B_Nspm = Eigen::Vector3d::Zero();  // linear drag, body axes [N s/m]

  // Rotor speed at which the four healthy rotors carry the weight: sqrt(m g / (4 b)).
  double hover_rotor_speed_radps() const;
  // Total thrust at the maximum rotor speed over the weight.
  double thrust_to_weight() const;
};

}  // namespace quadtune
