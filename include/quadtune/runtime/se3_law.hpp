#pragma once
// The geometric SE(3) baseline (docs/controller.md §8.1; Lee, Leok & McClamroch, "Geometric tracking
// control of a quadrotor UAV on SE(3)", CDC 2010, eqs. 15-16 and 11-14), written in the world
// frame with z up (the paper's z points down, hence the sign of g e3):
//   e_x = p - p_d,  e_v = v - v_d
//   F_d = -K_x e_x - K_v e_v + m g e3 + m p_d_ddot,         f = F_d . R e3
//   b3_d = F_d / |F_d|; R_d, Omega_d, Omega_dot_d from the flatness map (flatness.hpp) of a = F_d / m
//          and its derivatives, with the yaw psi_d (Z-Y-X, as the rest of the controller):
//          a_dot  = p_d_dddot - (K_x e_v + K_v e_a) / m,   a_ddot = p_d_ddddot - K_x e_a / m,
//          e_a = p_ddot - p_d_ddot with the vehicle's acceleration from the model,
//          p_ddot = (f_applied / m) R e3 - g e3 (the thrust applied on the previous tick); the
//          K_v e_jerk term of a_ddot is left out (it would need the measured jerk)
//   e_R = 1/2 vee(R_d^T R - R^T R_d),  e_Omega = Omega - R^T R_d Omega_d
//   M = -K_R e_R - K_Omega e_Omega + Omega x J Omega - J (Omega^ R^T R_d Omega_d - R^T R_d Omega_dot_d)
// K_x, K_v = diag(k_x, k_x, k_x,z) etc.: the horizontal pair from the gain set's outer_loop, the
// vertical pair from channel z; K_R, K_Omega per body axis from channels roll, pitch, yaw. m and J
// are the gain set's nominal vehicle. The output [f, M] goes to the mixer without tilt
// compensation (f is already the thrust along the body axis). A reference without jerk and snap
// (waypoints, CSV) gives them as zero. As in §7, F_d,z is floored at 0.1 m g so that the thrust
// never points down.
#include <Eigen/Core>
#include <Eigen/Geometry>  // cross
#include <cmath>

#include "quadtune/core/vehicle.hpp"
#include "quadtune/runtime/flatness.hpp"
#include "quadtune/runtime/gains.hpp"
#include "quadtune/runtime/measurement.hpp"
#include "quadtune/runtime/reference_sample.hpp"

namespace quadtune {

template <typename T>
struct Se3Output {
  Eigen::Matrix<T, 4, 1> wrench = Eigen::Matrix<T, 4, 1>::Zero();  // f [N], M [N m] (body)
  Eigen::Matrix<T, 3, 1> e_x = Eigen::Matrix<T, 3, 1>::Zero();
  Eigen::Matrix<T, 3, 1> e_v = Eigen::Matrix<T, 3, 1>::Zero();
  Eigen::Matrix<T, 3, 1> e_R = Eigen::Matrix<T, 3, 1>::Zero();
  Eigen::Matrix<T, 3, 1> e_Omega = Eigen::Matrix<T, 3, 1>::Zero();
  Eigen::Matrix<T, 3, 1> euler_d = Eigen::Matrix<T, 3, 1>::Zero();       // R_d in Z-Y-X angles
  Eigen::Matrix<T, 3, 1> euler_rate_d = Eigen::Matrix<T, 3, 1>::Zero();  // and their rates
};

template <typename T>
Eigen::Matrix<T, 3, 1> vee(const Eigen::Matrix<T, 3, 3>& S) {  // S skew: S = v^ -> v
  return {S(2, 1), S(0, 2), S(1, 0)};
}

template <typename T>
Eigen::Matrix<T, 3, 3> hat(const Eigen::Matrix<T, 3, 1>& v) {  // v^ w = v x w
  Eigen::Matrix<T, 3, 3> S;
  S << T(0.0), -v(2), v(1), v(2), T(0.0), -v(0), -v(1), v(0), T(0.0);
  return S;
}

template <typename T>
class Se3Law {
 public:
  explicit Se3Law(const VehicleParameters& nominal)
      : m_(nominal.mass_kg), g_(nominal.gravity_mps2), J_(nominal.inertia_kgm2) {}

  void reset() { f_applied_ = T(m_ * g_); }  // before the first tick: hover
  void observe_applied(const T& thrust) { f_applied_ = thrust; }

  Se3Output<T> compute(const ControllerGains<T>& k, const Measurement<T>& y, const ReferenceSample<T>& r) const {
    using namespace se3_gain;
    Se3Output<T> out;
    const Eigen::Matrix<T, 3, 1> kx(k.outer(proportional), k.outer(proportional), k.channel[0](proportional));
    const Eigen::Matrix<T, 3, 1> kv(k.outer(derivative), k.outer(derivative), k.channel[0](derivative));
    const Eigen::Matrix<T, 3, 1> kR(k.channel[1](proportional), k.channel[2](proportional), k.channel[3](proportional));
    const Eigen::Matrix<T, 3, 1> kW(k.channel[1](derivative), k.channel[2](derivative), k.channel[3](derivative));
    out.e_x = y.position_W_m - r.value.template head<3>();
    out.e_v = y.velocity_W_mps - r.rate.template head<3>();
    const Eigen::Matrix<T, 3, 3> R = rotation_zyx<T>(y.euler_rad);
    // F_d / m: the desired specific thrust, and its first two derivatives.
    Eigen::Matrix<T, 3, 1> a = r.accel.template head<3>() - (kx.cwiseProduct(out.e_x) + kv.cwiseProduct(out.e_v)) / T(m_);
    a(2) += T(g_);
    if (a(2) < T(0.1 * g_)) a(2) = T(0.1 * g_);
    Eigen::Matrix<T, 3, 1> e_a = (f_applied_ / T(m_)) * R.col(2) - r.accel.template head<3>();
    e_a(2) -= T(g_);
    const Eigen::Matrix<T, 3, 1> a_dot =
        r.jerk.template head<3>() - (kx.cwiseProduct(out.e_v) + kv.cwiseProduct(e_a)) / T(m_);
    const Eigen::Matrix<T, 3, 1> a_ddot = r.snap.template head<3>() - kx.cwiseProduct(e_a) / T(m_);
    const FlatAttitude<T> d = flat_attitude<T>(a, a_dot, a_ddot, r.value(3), r.rate(3), r.accel(3));
    const Eigen::Matrix<T, 3, 1> W = body_rates_from_euler<T>(y.euler_rad, y.euler_rate_radps);
    const Eigen::Matrix<T, 3, 3> RtRd = R.transpose() * d.R;
    out.e_R = T(0.5) * vee<T>(d.R.transpose() * R - RtRd);
    const Eigen::Matrix<T, 3, 1> W_d = RtRd * d.body_rate;  // Omega_d in the body frame
    out.e_Omega = W - W_d;
    const Eigen::Matrix<T, 3, 1> JW = J_.template cast<T>().cwiseProduct(W);
    const Eigen::Matrix<T, 3, 1> feedforward = hat<T>(W) * W_d - RtRd * d.body_accel;
    out.wrench(0) = T(m_) * a.dot(R.col(2));
    out.wrench.template tail<3>() = -kR.cwiseProduct(out.e_R) - kW.cwiseProduct(out.e_Omega) + W.cross(JW) -
                                    J_.template cast<T>().cwiseProduct(feedforward);
    out.euler_d = d.euler;
    out.euler_rate_d = d.euler_rate;
    return out;
  }

 private:
  double m_, g_;
  Eigen::Vector3d J_;  // principal moments of inertia, the nominal vehicle's
  T f_applied_ = T(m_ * g_);  // the thrust the mixer applied on the previous tick [N]
};

}  // namespace quadtune
