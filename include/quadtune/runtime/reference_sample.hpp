#pragma once
// The desired trajectory at one instant, with its analytic time derivatives.
// Channels as in flight_mode.hpp: [z, roll, pitch, yaw] (attitude mode) or [x, y, z, yaw] (position).
// value, rate and accel are always given. jerk and snap (the third and fourth derivatives) are
// given when `flat` is true: the reference is smooth to snap and these are its analytic derivatives
// (circle, figure-eight, holds, sums of sines, minimum-snap waypoints, quintic CSV splines;
// docs/controller.md §7.3). Position mode then feeds the attitude channels
// from the flat outputs (docs/controller.md §7.2); otherwise jerk and snap are zero and a command
// filter supplies the attitude references' derivatives (§7.1).
#include <Eigen/Core>

namespace quadtune {

template <typename T>
struct ReferenceSample {
  Eigen::Matrix<T, 4, 1> value = Eigen::Matrix<T, 4, 1>::Zero();
  Eigen::Matrix<T, 4, 1> rate = Eigen::Matrix<T, 4, 1>::Zero();
  Eigen::Matrix<T, 4, 1> accel = Eigen::Matrix<T, 4, 1>::Zero();
  Eigen::Matrix<T, 4, 1> jerk = Eigen::Matrix<T, 4, 1>::Zero();
  Eigen::Matrix<T, 4, 1> snap = Eigen::Matrix<T, 4, 1>::Zero();
  bool flat = false;  // jerk and snap are the reference's own analytic derivatives

  template <typename U>
  ReferenceSample<U> cast() const {
    return {value.template cast<U>(), rate.template cast<U>(), accel.template cast<U>(),
            jerk.template cast<U>(), snap.template cast<U>(), flat};
  }
};

}  // namespace quadtune
