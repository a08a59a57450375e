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

// An airframe file: the vehicle's parameters (core/vehicle.hpp; `name` is the airframe's name)
// with their sources, and what only the plant needs.
struct Airframe : VehicleParameters {
  std::string description;
  std::vector<AirframeSource> sources;
  std::vector<std::string> assumptions;

  double motor_time_constant_s = 0.0;  // tau_m; 0 means ideal motors
  Eigen::Vector3d drag_coefficient_B_Nspm = Eigen::Vector3d::Zero();  // linear drag, body axes [N s/m]
};

}  // namespace quadtune
