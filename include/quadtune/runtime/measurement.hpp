#pragma once
// What the flight computer's state estimator hands the controller each tick.
#include <Eigen/Core>

namespace quadtune {

template <typename T>
struct Measurement {
  Eigen::Matrix<T, 3, 1> position_W_m = Eigen::Matrix<T, 3, 1>::Zero();     // world, z up
  Eigen::Matrix<T, 3, 1> velocity_W_mps = Eigen::Matrix<T, 3, 1>::Zero();
  Eigen::Matrix<T, 3, 1> euler_rad = Eigen::Matrix<T, 3, 1>::Zero();        // roll, pitch, yaw (Z-Y-X)
  Eigen::Matrix<T, 3, 1> euler_rate_radps = Eigen::Matrix<T, 3, 1>::Zero(); // their time derivatives (paper eq. 4)
};

}  // namespace quadtune
