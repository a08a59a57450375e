#pragma once
// The desired trajectory at one instant, with its analytic first and second time derivatives.
// Channels as in flight_mode.hpp: [z, roll, pitch, yaw] (attitude mode) or [x, y, z, yaw] (position).
#include <Eigen/Core>

namespace quadtune {

template <typename T>
struct ReferenceSample {
  Eigen::Matrix<T, 4, 1> value = Eigen::Matrix<T, 4, 1>::Zero();
  Eigen::Matrix<T, 4, 1> rate = Eigen::Matrix<T, 4, 1>::Zero();
  Eigen::Matrix<T, 4, 1> accel = Eigen::Matrix<T, 4, 1>::Zero();

  template <typename U>
  ReferenceSample<U> cast() const {
    return {value.template cast<U>(), rate.template cast<U>(), accel.template cast<U>()};
  }
};

}  // namespace quadtune
