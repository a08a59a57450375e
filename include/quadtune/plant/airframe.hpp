#pragma once
// Physical parameters of one quadrotor (docs/plant.md). Loaded from
// problems/airframes/*.json by io/airframe_file.hpp; SI units throughout.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "quadtune/core/vehicle.hpp"

namespace quadtune {

struct AirframeSource {
  std::string reference;   // publication or project
  std::string repository;  // owner/name, empty if not from a repository
  std::string file;
  std::string commit;
};

// Rotor and frame aerodynamics beyond b Omega^2 thrust (docs/plant.md §2.1). Zero means off; with every
// coefficient zero the plant is exactly the one without this block.
struct RotorAerodynamics {
  double rotor_drag_kg_per_rad = 0.0;          // k_d: in-plane H force -Omega k_d v_i,xy per rotor
  double induced_inflow_kg_per_rad = 0.0;      // k_z: axial force -Omega k_z v_i,z per rotor
  double translational_lift_kg_per_m = 0.0;    // k_h: extra thrust k_h (v_i,x^2 + v_i,y^2) per rotor
  double flapping_kgm_per_rad = 0.0;           // k_flap: moment -k_flap Omega (v_i x e_z) per rotor
  Eigen::Vector3d parasitic_drag_kg_per_m = Eigen::Vector3d::Zero();  // c_D: -|v_b| diag(c_D) v_b
  double rotor_hub_height_m = 0.0;             // z_B of every rotor hub above the centre of mass

  // Whether any term acts (the hub height alone changes nothing).
  bool active() const {
    return rotor_drag_kg_per_rad != 0.0 || induced_inflow_kg_per_rad != 0.0 || translational_lift_kg_per_m != 0.0 ||
           flapping_kgm_per_rad != 0.0 || (parasitic_drag_kg_per_m.array() != 0.0).any();
  }
};

// An airframe file: the vehicle's parameters (core/vehicle.hpp; `name` is the airframe's name)
// with their sources, and what only the plant needs.
struct Airframe : VehicleParameters {
  std::string description;
  std::vector<AirframeSource> sources;
  std::vector<std::string> assumptions;

  double motor_time_constant_s = 0.0;  // tau_m; 0 means ideal motors
  Eigen::Vector3d drag_coefficient_B_Nspm = Eigen::Vector3d::Zero();  // linear drag, body axes [N s/m]
  RotorAerodynamics aerodynamics;
};

}  // namespace quadtune
