#pragma once
// Full rigid-body quadrotor (docs/plant.md §2; paper eqs. 5-7 without the small-angle eq. 8):
//   p_dot = v
//   m v_dot = -m g e3 + R e3 sum(T_i) + F_ext_W - R K_drag R^T (v - v_wind)
//   q_dot = 1/2 q (x) (0, w)
//   I w_dot = -w x I w + M_rotors + M_ext_B
//   Omega_dot_i = (clip(Omega_cmd_i) - Omega_i) / tau_i     (tau_i = tau_m unless a scenario scales it)
// with T_i = eta_i b Omega_i^2 and reaction torque +-eta_i k Omega_i^2 (rotor_layout.hpp), plus, when the
// airframe's aerodynamics are on, rotor drag, induced inflow, translational lift, flapping and
// parasitic frame drag (docs/plant.md §2.1; add_rotor_aerodynamics below).
// Written once for any scalar T: double, float and ceres::Jet (the tuner differentiates through it).
#include <array>

#include "quadtune/plant/airframe.hpp"
#include "quadtune/plant/quadrotor_state.hpp"
#include "quadtune/core/passive_scalar.hpp"

namespace quadtune {

// The true plant the simulator integrates: an airframe, possibly perturbed by a scenario.
struct PlantModel : VehicleParameters {
  // From the rotor geometry, cached for the dynamics' inner loop.
  Eigen::Matrix<double, 2, 4> rotor_positions_B_m = Eigen::Matrix<double, 2, 4>::Zero();
  std::array<double, 4> rotor_yaw_sign{1.0, -1.0, 1.0, -1.0};
  Eigen::Vector4d motor_efficiency = Eigen::Vector4d::Ones();  // eta_i in (0, 1]
  // tau_i per motor: the airframe's tau_m for each, unless a scenario scales them (docs/plant.md §2.2,
  // §5.4). All zero: ideal motors; a scale is positive, so either all are zero or none is.
  Eigen::Vector4d motor_time_constants_s = Eigen::Vector4d::Zero();
  Eigen::Vector3d drag_coefficient_B_Nspm = Eigen::Vector3d::Zero();
  RotorAerodynamics aerodynamics;

  static PlantModel from_airframe(const Airframe& airframe) {
    PlantModel m;
    static_cast<VehicleParameters&>(m) = airframe;
    m.rotor_positions_B_m = airframe.rotors.positions_B_m();
    for (int i = 0; i < 4; ++i) m.rotor_yaw_sign[static_cast<std::size_t>(i)] = airframe.rotors.yaw_sign(i);
    m.motor_time_constants_s.setConstant(airframe.motor_time_constant_s);
    m.drag_coefficient_B_Nspm = airframe.drag_coefficient_B_Nspm;
    m.aerodynamics = airframe.aerodynamics;
    return m;
  }

  bool ideal_motors() const { return (motor_time_constants_s.array() <= 0.0).all(); }
};

// What acts on the plant during one control period (held constant across it: zero-order hold).
template <typename T>
struct PlantInput {
  Vec4<T> rotor_speed_cmd_radps = Vec4<T>::Zero();
  Vec3<T> force_ext_W_N = Vec3<T>::Zero();
  Vec3<T> torque_ext_B_Nm = Vec3<T>::Zero();
  Vec3<T> wind_W_mps = Vec3<T>::Zero();
};

template <typename T>
T clamp_scalar(const T& value, double lo, double hi) {
  if (value < T(lo)) return T(lo);
  if (value > T(hi)) return T(hi);
  return value;
}

// Commanded rotor speeds after the speed limits.
template <typename T>
Vec4<T> clipped_rotor_command(const PlantModel& model, const Vec4<T>& cmd) {
  Vec4<T> c;
  for (int i = 0; i < 4; ++i) c(i) = clamp_scalar(cmd(i), model.rotor_speed_min_radps, model.rotor_speed_max_radps);
  return c;
}

// Total thrust along +z_B and torques about the body axes produced by the rotors at speeds Omega.
template <typename T>
void rotor_wrench(const PlantModel& model, const Vec4<T>& Omega, T& thrust_N, Vec3<T>& torque_B_Nm) {
  using P = Passive<T>;
  thrust_N = T(0.0);
  torque_B_Nm.setZero();
  for (int i = 0; i < 4; ++i) {
    const T omega_sq = Omega(i) * Omega(i);
    const T thrust_i = omega_sq * P(model.motor_efficiency(i) * model.thrust_coefficient);
    thrust_N += thrust_i;
    torque_B_Nm(0) += thrust_i * P(model.rotor_positions_B_m(1, i));
    torque_B_Nm(1) -= thrust_i * P(model.rotor_positions_B_m(0, i));
    torque_B_Nm(2) += omega_sq * P(model.rotor_yaw_sign[static_cast<std::size_t>(i)] * model.motor_efficiency(i) *
                                   model.torque_coefficient);
  }
}

// Adds the aerodynamic force and moment (body frame) to force_B_N and torque_B_Nm (docs/plant.md §2.1).
// Rotor i sits at r_i = (x_i, y_i, h) and sees the airspeed v_i = v_rel_B + w_B x r_i:
//   T_i += k_h (v_i,x^2 + v_i,y^2)                 translational lift, along +z_B
//   H_i  = -Omega_i diag(k_d, k_d, k_z) v_i         rotor drag and induced inflow
//   M_i  = -k_flap Omega_i (v_i x e_z)              blade flapping
//   D    = -|v_b| diag(c_D) v_b, v_b = v_rel_B      parasitic frame drag at the centre of mass
// F += sum(k_h-lift e_z + H_i) + D, M += sum r_i x (k_h-lift e_z + H_i) + sum M_i.
template <typename T>
void add_rotor_aerodynamics(const PlantModel& model, const Vec3<T>& v_rel_B, const Vec3<T>& w_B, const Vec4<T>& Omega,
                            Vec3<T>& force_B_N, Vec3<T>& torque_B_Nm) {
  using P = Passive<T>;
  using std::sqrt;
  const RotorAerodynamics& a = model.aerodynamics;
  for (int i = 0; i < 4; ++i) {
    const P x = P(model.rotor_positions_B_m(0, i)), y = P(model.rotor_positions_B_m(1, i)), h = P(a.rotor_hub_height_m);
    Vec3<T> v_i;  // v_rel_B + w_B x r_i, r_i a passive constant
    v_i(0) = v_rel_B(0) + w_B(1) * h - w_B(2) * y;
    v_i(1) = v_rel_B(1) + w_B(2) * x - w_B(0) * h;
    v_i(2) = v_rel_B(2) + w_B(0) * y - w_B(1) * x;
    Vec3<T> f;
    f(0) = Omega(i) * v_i(0) * P(-a.rotor_drag_kg_per_rad);
    f(1) = Omega(i) * v_i(1) * P(-a.rotor_drag_kg_per_rad);
    f(2) = Omega(i) * v_i(2) * P(-a.induced_inflow_kg_per_rad) +
           (v_i(0) * v_i(0) + v_i(1) * v_i(1)) * P(a.translational_lift_kg_per_m);
    force_B_N += f;
    torque_B_Nm(0) += f(2) * y - f(1) * h;  // r_i x f
    torque_B_Nm(1) += f(0) * h - f(2) * x;
    torque_B_Nm(2) += f(1) * x - f(0) * y;
    // v_i x e_z = (v_i,y, -v_i,x, 0)
    const T flap = Omega(i) * P(-a.flapping_kgm_per_rad);
    torque_B_Nm(0) += flap * v_i(1);
    torque_B_Nm(1) -= flap * v_i(0);
  }
  // |v_b| is not differentiable at 0, but D and its derivative (both O(|v_b|)) are 0 there: the
  // branch keeps Jet derivatives finite (sqrt(0) would give inf * 0 = NaN).
  const T speed_sq = v_rel_B.squaredNorm();
  if (speed_sq > T(0.0)) {
    const T speed = sqrt(speed_sq);
    for (int j = 0; j < 3; ++j) force_B_N(j) -= speed * v_rel_B(j) * P(a.parasitic_drag_kg_per_m(j));
  }
}

// x_dot = f(x, u).
template <typename T>
PlantState<T> plant_derivative(const PlantModel& model, const PlantState<T>& x, const PlantInput<T>& u) {
  using P = Passive<T>;  // model constants multiply as plain numbers (passive_scalar.hpp)
  const Vec4<T> q = quaternion_WB(x);
  const Vec3<T> v_W = velocity_W(x);
  const Vec3<T> w_B = rates_B(x);
  const Vec4<T> Omega = rotor_speeds(x);
  const Mat3<T> R_WB = rotation_WB<T>(q);

  T thrust_N;
  Vec3<T> torque_B_Nm;
  rotor_wrench<T>(model, Omega, thrust_N, torque_B_Nm);

  const Vec3<T> v_rel_B = R_WB.transpose() * (v_W - u.wind_W_mps);
  Vec3<T> force_B_N;
  for (int i = 0; i < 3; ++i) force_B_N(i) = v_rel_B(i) * P(-model.drag_coefficient_B_Nspm(i));
  force_B_N(2) += thrust_N;
  if (model.aerodynamics.active()) add_rotor_aerodynamics<T>(model, v_rel_B, w_B, Omega, force_B_N, torque_B_Nm);

  PlantState<T> dx;
  dx.template segment<3>(state_index::p) = v_W;
  Vec3<T> a_W = (R_WB * force_B_N + u.force_ext_W_N) * P(1.0 / model.mass_kg);
  a_W(2) -= T(model.gravity_mps2);
  dx.template segment<3>(state_index::v) = a_W;

  // q_dot = 1/2 q (x) (0, w)
  const T qw = q(0);
  const Vec3<T> qv = q.template tail<3>();
  dx(state_index::q) = qv.dot(w_B) * P(-0.5);
  dx.template segment<3>(state_index::q + 1) = (qw * w_B + qv.cross(w_B)) * P(0.5);

  // Euler's equations (paper eq. 5): I w_dot = M - w x I w
  Vec3<T> Iw;
  for (int i = 0; i < 3; ++i) Iw(i) = w_B(i) * P(model.inertia_kgm2(i));
  const Vec3<T> M = torque_B_Nm + u.torque_ext_B_Nm - w_B.cross(Iw);
  for (int i = 0; i < 3; ++i) dx(state_index::w + i) = M(i) * P(1.0 / model.inertia_kgm2(i));

  if (model.ideal_motors()) {
    dx.template segment<4>(state_index::rotor).setZero();
  } else {
    // Each motor its own first-order lag; with equal tau_i these are the same products, bit for bit,
    // as the former (cmd - Omega) / tau_m.
    const Vec4<T> cmd = clipped_rotor_command<T>(model, u.rotor_speed_cmd_radps);
    for (int i = 0; i < 4; ++i)
      dx(state_index::rotor + i) = (cmd(i) - Omega(i)) * P(1.0 / model.motor_time_constants_s(i));
  }
  return dx;
}

// At the start of each control period: ideal motors jump to the (clipped) command.
template <typename T>
void apply_held_command(const PlantModel& model, PlantState<T>& x, const PlantInput<T>& u) {
  if (model.ideal_motors()) rotor_speeds(x) = clipped_rotor_command<T>(model, u.rotor_speed_cmd_radps);
}

// Projects the attitude back onto the unit quaternions after a step.
template <typename T>
void renormalize_attitude(PlantState<T>& x) {
  using std::sqrt;
  const T n = sqrt(quaternion_WB(x).squaredNorm());
  quaternion_WB(x) /= n;
}

}  // namespace quadtune
