#pragma once
// Virtual inputs to rotor speed commands (docs/controller.md §6; paper eq. 10):
//   U1 = u_z / max(cos(phi) cos(theta), floor)  (tilt compensation keeps g_z close to 1/m)
//   U2..U4 = u_roll, u_pitch, u_yaw
//   Omega^2 = A^-1 U (rotor_layout.hpp), clipped to [Omega_min^2, Omega_max^2], Omega = sqrt
// It reports how many rotors saturated and the virtual inputs actually applied, A Omega_clipped^2
// mapped back through the tilt compensation, which the estimator filters (docs/controller.md §3.1).
// allocate() maps a thrust and torques as they are (no tilt compensation): the se3 law's wrench.
#include <Eigen/LU>
#include <cmath>

#include "quadtune/runtime/gains.hpp"
#include "quadtune/core/passive_scalar.hpp"

namespace quadtune {

template <typename T>
struct MixerOutput {
  Eigen::Matrix<T, 4, 1> rotor_speed_cmd_radps;
  Eigen::Matrix<T, 4, 1> virtual_input_applied;  // [u_z (N), u_roll, u_pitch, u_yaw (N m)]
  int saturated_rotors = 0;
  bool tilt_floor_active = false;  // cos(phi) cos(theta) fell below the floor: U1 is under-compensated
};

// M x, M a constant matrix, each entry summed in index order from 0.
template <typename T>
Eigen::Matrix<T, 4, 1> constant_product(const Eigen::Matrix4d& M, const Eigen::Matrix<T, 4, 1>& x) {
  using P = Passive<T>;
  Eigen::Matrix<T, 4, 1> y = Eigen::Matrix<T, 4, 1>::Zero();
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) y(i) += x(j) * P(M(i, j));
  return y;
}

class Mixer {
 public:
  Mixer(const VehicleParameters& v, double tilt_cos_floor)
      : allocation_(v.rotors.allocation(v.thrust_coefficient, v.torque_coefficient)),
        inverse_(allocation_.inverse()),
        omega2_min_(v.rotor_speed_min_radps * v.rotor_speed_min_radps),
        omega2_max_(v.rotor_speed_max_radps * v.rotor_speed_max_radps),
        omega_min_(v.rotor_speed_min_radps),
        omega_max_(v.rotor_speed_max_radps),
        tilt_cos_floor_(tilt_cos_floor) {}

  template <typename T>
  MixerOutput<T> mix(const Eigen::Matrix<T, 4, 1>& u, const T& roll, const T& pitch) const {
    using std::cos;
    using std::sqrt;
    T tilt = cos(roll) * cos(pitch);
    MixerOutput<T> out;
    if (tilt < T(tilt_cos_floor_)) {
      tilt = T(tilt_cos_floor_);
      out.tilt_floor_active = true;
    }
    Eigen::Matrix<T, 4, 1> U = u;
    U(0) = u(0) / tilt;
    allocate_into(U, out);
    out.virtual_input_applied(0) *= tilt;
    return out;
  }

  // U = [thrust (N), torques (N m)] to rotor speeds, clipped; no tilt compensation.
  template <typename T>
  MixerOutput<T> allocate(const Eigen::Matrix<T, 4, 1>& U) const {
    MixerOutput<T> out;
    allocate_into(U, out);
    return out;
  }

  const Eigen::Matrix4d& allocation() const { return allocation_; }

 private:
  template <typename T>
  void allocate_into(const Eigen::Matrix<T, 4, 1>& U, MixerOutput<T>& out) const {
    using std::sqrt;
    const Eigen::Matrix<T, 4, 1> omega2 = constant_product(inverse_, U);
    Eigen::Matrix<T, 4, 1> omega2_applied;
    for (int i = 0; i < 4; ++i) {
      if (omega2(i) <= T(omega2_min_)) {  // constants: no derivative flows through a clipped rotor
        omega2_applied(i) = T(omega2_min_);
        out.rotor_speed_cmd_radps(i) = T(omega_min_);
        ++out.saturated_rotors;
      } else if (omega2(i) >= T(omega2_max_)) {
        omega2_applied(i) = T(omega2_max_);
        out.rotor_speed_cmd_radps(i) = T(omega_max_);
        ++out.saturated_rotors;
      } else {
        omega2_applied(i) = omega2(i);
        out.rotor_speed_cmd_radps(i) = sqrt(omega2(i));
      }
    }
    out.virtual_input_applied = constant_product(allocation_, omega2_applied);
  }

  Eigen::Matrix4d allocation_, inverse_;
  double omega2_min_, omega2_max_, omega_min_, omega_max_, tilt_cos_floor_;
};

}  // namespace quadtune
