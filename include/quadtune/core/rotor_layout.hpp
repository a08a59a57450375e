#pragma once
// Rotor geometry and the allocation between squared rotor speeds and the virtual inputs
// U = [U1 total thrust, U2 roll torque, U3 pitch torque, U4 yaw torque] (paper eq. 10).
//
// Body frame: x forward, y left, z up (FLU). A rotor at (x_i, y_i) with thrust T_i along +z_B
// produces the torque r_i x T_i e3 = (y_i T_i, -x_i T_i, 0). Its reaction torque about +z_B is
// +k Omega_i^2 for a rotor that spins clockwise seen from above, -k Omega_i^2 for counter-clockwise.
//
// Rotor numbering (1-based in files and CSV columns, 0-based in code):
//   plus: 1 front (+x), 2 right (-y), 3 back (-x), 4 left (+y)                 (the paper's eq. 10)
//   x:    1 front-right, 2 back-left, 3 front-left, 4 back-right, arms at 45 deg (PX4's quad-x order)
// With the plus layout and spins {cw, ccw, cw, ccw} the allocation is exactly the paper's eq. (10):
//   U1 = b sum Omega_i^2, U2 = d b (Omega_4^2 - Omega_2^2), U3 = d b (Omega_3^2 - Omega_1^2),
//   U4 = k (Omega_1^2 - Omega_2^2 + Omega_3^2 - Omega_4^2).
#include <Eigen/Core>
#include <Eigen/LU>
#include <array>
#include <cmath>
#include <string>

namespace quadtune {

enum class RotorLayout { plus, x };
enum class RotorSpin { cw, ccw };

struct RotorGeometry {
  RotorLayout layout = RotorLayout::plus;
  double arm_m = 0.0;                        // hub-to-centre-of-mass distance d
  std::array<RotorSpin, 4> spin{RotorSpin::cw, RotorSpin::ccw, RotorSpin::cw, RotorSpin::ccw};

  // Rotor hub positions in the body frame, (x_i, y_i) in metres.
  Eigen::Matrix<double, 2, 4> positions_B_m() const {
    Eigen::Matrix<double, 2, 4> r;
    if (layout == RotorLayout::plus) {
      r << arm_m, 0.0, -arm_m, 0.0,
           0.0, -arm_m, 0.0, arm_m;
    } else {
      const double a = arm_m / std::sqrt(2.0);
      r << a, -a, a, -a,
           -a, a, a, -a;
    }
    return r;
  }

  // Sign of rotor i's reaction torque about +z_B.
  double yaw_sign(int i) const { return spin[static_cast<std::size_t>(i)] == RotorSpin::cw ? 1.0 : -1.0; }

  // Empty if the spins give independent yaw authority, else what is wrong: opposite rotors must
  // share a spin and the two pairs must spin opposite ways.
  std::string spin_problem() const {
    const std::size_t plus_opposite[4] = {2, 3, 0, 1};  // plus: 1-3, 2-4
    const std::size_t x_opposite[4] = {1, 0, 3, 2};     // x: front-right/back-left, front-left/back-right
    for (std::size_t i = 0; i < 4; ++i) {
      const std::size_t j = layout == RotorLayout::plus ? plus_opposite[i] : x_opposite[i];
      if (spin[i] != spin[j])
        return "opposite rotors (" + std::to_string(i + 1) + " and " + std::to_string(j + 1) +
               ") must spin the same way, and the two pairs opposite ways";
    }
    if (spin[0] == spin[layout == RotorLayout::plus ? 1 : 2])
      return "needs two \"cw\" and two \"ccw\" rotors, the pairs of opposite rotors spinning opposite ways";
    return {};
  }

  // A with U = A * (eta_i Omega_i^2) for thrust coefficient b [N/(rad/s)^2] and torque coefficient
  // k [N m/(rad/s)^2].
  Eigen::Matrix4d allocation(double b, double k) const {
    const Eigen::Matrix<double, 2, 4> r = positions_B_m();
    Eigen::Matrix4d A;
    for (int i = 0; i < 4; ++i) {
      A(0, i) = b;
      A(1, i) = b * r(1, i);
      A(2, i) = -b * r(0, i);
      A(3, i) = k * yaw_sign(i);
    }
    return A;
  }
};

inline const char* to_string(RotorLayout layout) { return layout == RotorLayout::plus ? "plus" : "x"; }
inline const char* to_string(RotorSpin spin) { return spin == RotorSpin::cw ? "cw" : "ccw"; }

}  // namespace quadtune
