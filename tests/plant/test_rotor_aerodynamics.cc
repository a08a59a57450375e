// Rotor and frame aerodynamics (docs/plant.md §2.1): off means the previous plant bit for bit, and
// each term against a hand computation; Jet derivatives against central differences.
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

#include "quadtune/plant/quadrotor_dynamics.hpp"
#include "test_support.hpp"

namespace quadtune {
namespace {

using Jet = ceres::Jet<double, kStateSize>;

// The plant's right-hand side as it was before the aerodynamics (commit a533375), copied verbatim
// apart from names, so that the all-zero case can be compared bit for bit.
PlantState<double> previous_plant_derivative(const PlantModel& model, const PlantState<double>& x,
                                             const PlantInput<double>& u) {
  const Eigen::Vector4d q = quaternion_WB(x);
  const Eigen::Vector3d v_W = velocity_W(x);
  const Eigen::Vector3d w_B = rates_B(x);
  const Eigen::Vector4d Omega = rotor_speeds(x);
  const Eigen::Matrix3d R_WB = rotation_WB<double>(q);

  double thrust_N = 0.0;
  Eigen::Vector3d torque_B_Nm = Eigen::Vector3d::Zero();
  for (int i = 0; i < 4; ++i) {
    const double omega_sq = Omega(i) * Omega(i);
    const double thrust_i = omega_sq * (model.motor_efficiency(i) * model.thrust_coefficient);
    thrust_N += thrust_i;
    torque_B_Nm(0) += thrust_i * model.rotor_positions_B_m(1, i);
    torque_B_Nm(1) -= thrust_i * model.rotor_positions_B_m(0, i);
    torque_B_Nm(2) += omega_sq * (model.rotor_yaw_sign[static_cast<std::size_t>(i)] * model.motor_efficiency(i) *
                                  model.torque_coefficient);
  }
  const Eigen::Vector3d v_rel_B = R_WB.transpose() * (v_W - u.wind_W_mps);
  Eigen::Vector3d force_B_N;
  for (int i = 0; i < 3; ++i) force_B_N(i) = v_rel_B(i) * (-model.drag_coefficient_B_Nspm(i));
  force_B_N(2) += thrust_N;

  PlantState<double> dx;
  dx.segment<3>(state_index::p) = v_W;
  Eigen::Vector3d a_W = (R_WB * force_B_N + u.force_ext_W_N) * (1.0 / model.mass_kg);
  a_W(2) -= model.gravity_mps2;
  dx.segment<3>(state_index::v) = a_W;
  const double qw = q(0);
  const Eigen::Vector3d qv = q.tail<3>();
  dx(state_index::q) = qv.dot(w_B) * -0.5;
  dx.segment<3>(state_index::q + 1) = (qw * w_B + qv.cross(w_B)) * 0.5;
  Eigen::Vector3d Iw;
  for (int i = 0; i < 3; ++i) Iw(i) = w_B(i) * model.inertia_kgm2(i);
  const Eigen::Vector3d M = torque_B_Nm + u.torque_ext_B_Nm - w_B.cross(Iw);
  for (int i = 0; i < 3; ++i) dx(state_index::w + i) = M(i) * (1.0 / model.inertia_kgm2(i));
  if (model.ideal_motors()) {
    dx.segment<4>(state_index::rotor).setZero();
  } else {
    const Eigen::Vector4d cmd = clipped_rotor_command<double>(model, u.rotor_speed_cmd_radps);
    // the former single tau_m (every motor has the airframe's here)
    dx.segment<4>(state_index::rotor) = (cmd - Omega) * (1.0 / model.motor_time_constants_s(0));
  }
  return dx;
}

RotorAerodynamics all_on() {
  RotorAerodynamics a;
  a.rotor_drag_kg_per_rad = 8.06428e-5;
  a.induced_inflow_kg_per_rad = 2.32e-4;
  a.translational_lift_kg_per_m = 3.39e-3;
  a.flapping_kgm_per_rad = 2.0e-5;
  a.parasitic_drag_kg_per_m = Eigen::Vector3d(0.005, 0.007, 0.01);
  a.rotor_hub_height_m = 0.03;
  return a;
}

PlantModel model_with(const RotorAerodynamics& aero, RotorLayout layout = RotorLayout::x, double tau = 0.02) {
  Airframe a = test::synthetic_airframe(layout, tau);
  a.aerodynamics = aero;
  return PlantModel::from_airframe(a);
}

struct Point {
  PlantState<double> x;
  PlantInput<double> u;
};

Point random_point(std::mt19937& rng) {
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  Point p;
  p.x.setZero();
  p.x.segment<3>(state_index::p) = Eigen::Vector3d(U(rng), U(rng), 1.0 + U(rng));
  p.x.segment<3>(state_index::v) = 4.0 * Eigen::Vector3d(U(rng), U(rng), U(rng));
  quaternion_WB(p.x) = quaternion_from_euler_zyx(0.5 * U(rng), 0.5 * U(rng), 3.0 * U(rng));
  p.x.segment<3>(state_index::w) = 3.0 * Eigen::Vector3d(U(rng), U(rng), U(rng));
  for (int i = 0; i < 4; ++i) p.x(state_index::rotor + i) = 600.0 + 200.0 * U(rng);
  for (int i = 0; i < 4; ++i) p.u.rotor_speed_cmd_radps(i) = 600.0 + 300.0 * U(rng);
  p.u.force_ext_W_N = Eigen::Vector3d(U(rng), U(rng), U(rng));
  p.u.torque_ext_B_Nm = 0.01 * Eigen::Vector3d(U(rng), U(rng), U(rng));
  p.u.wind_W_mps = 3.0 * Eigen::Vector3d(U(rng), U(rng), U(rng));
  return p;
}

bool bitwise_equal(const PlantState<double>& a, const PlantState<double>& b) {
  return std::memcmp(a.data(), b.data(), sizeof(double) * kStateSize) == 0;
}

TEST(RotorAerodynamics, AllZeroIsThePreviousPlantBitForBit) {
  RotorAerodynamics zero;
  zero.rotor_hub_height_m = 0.05;  // geometry alone must change nothing
  for (RotorLayout layout : {RotorLayout::plus, RotorLayout::x}) {
    for (double tau : {0.0, 0.02}) {
      Airframe a = test::synthetic_airframe(layout, tau);
      a.drag_coefficient_B_Nspm = Eigen::Vector3d(0.1, 0.2, 0.3);  // the linear drag stays an option
      a.aerodynamics = zero;
      PlantModel model = PlantModel::from_airframe(a);
      model.motor_efficiency = Eigen::Vector4d(1.0, 0.9, 0.95, 0.8);
      PlantModel on = model;
      on.aerodynamics = all_on();
      std::mt19937 rng(7);
      for (int k = 0; k < 200; ++k) {
        const Point p = random_point(rng);
        const PlantState<double> now = plant_derivative<double>(model, p.x, p.u);
        const PlantState<double> before = previous_plant_derivative(model, p.x, p.u);
        ASSERT_TRUE(bitwise_equal(now, before)) << "sample " << k << "\nnow    " << now.transpose()
                                                << "\nbefore " << before.transpose();
        // Not trivially equal: the same point with the aerodynamics on differs in v_dot and w_dot.
        const PlantState<double> with_aero = plant_derivative<double>(on, p.x, p.u);
        ASSERT_GT((with_aero - before).segment<3>(state_index::v).norm(), 1e-6) << k;
        ASSERT_GT((with_aero - before).segment<3>(state_index::w).norm(), 1e-6) << k;
      }
    }
  }
}

TEST(RotorAerodynamics, PureTranslationGivesTheAnalyticForce) {
  // Level, not rotating, all rotors at Omega0, ideal motors, no wind: every rotor sees v_i = v_b.
  const RotorAerodynamics aero = all_on();
  const PlantModel model = model_with(aero, RotorLayout::x, 0.0);
  const double Omega0 = 700.0;
  for (double yaw : {0.0, 0.7}) {
    PlantState<double> x = state_at_rest<double>(Eigen::Vector3d(0, 0, 1), Eigen::Vector4d::Constant(Omega0));
    quaternion_WB(x) = quaternion_from_euler_zyx(0.0, 0.0, yaw);
    velocity_W(x) = Eigen::Vector3d(3.0, -2.0, 0.5);
    PlantInput<double> u;
    u.rotor_speed_cmd_radps = Eigen::Vector4d::Constant(Omega0);
    // Body-frame velocity of a yawed level vehicle: v_b = Rz(yaw)^T v_W, by hand.
    const double c = std::cos(yaw), s = std::sin(yaw);
    const double vx = c * 3.0 + s * -2.0, vy = -s * 3.0 + c * -2.0, vz = 0.5;
    const double speed = std::sqrt(vx * vx + vy * vy + vz * vz);
    const double kf = model.thrust_coefficient;
    const double Fx = -4.0 * Omega0 * aero.rotor_drag_kg_per_rad * vx - speed * aero.parasitic_drag_kg_per_m(0) * vx;
    const double Fy = -4.0 * Omega0 * aero.rotor_drag_kg_per_rad * vy - speed * aero.parasitic_drag_kg_per_m(1) * vy;
    const double Fz = 4.0 * (kf * Omega0 * Omega0 + aero.translational_lift_kg_per_m * (vx * vx + vy * vy)) -
                      4.0 * Omega0 * aero.induced_inflow_kg_per_rad * vz - speed * aero.parasitic_drag_kg_per_m(2) * vz;
    const PlantState<double> dx = plant_derivative<double>(model, x, u);
    const double m = model.mass_kg;
    EXPECT_NEAR(dx(state_index::v + 0), (c * Fx - s * Fy) / m, 1e-12) << yaw;
    EXPECT_NEAR(dx(state_index::v + 1), (s * Fx + c * Fy) / m, 1e-12) << yaw;
    EXPECT_NEAR(dx(state_index::v + 2), Fz / m - model.gravity_mps2, 1e-12) << yaw;
    // Moments: the H forces act at the hub height h, M = sum r_i x H = 4 h (-H_y, H_x, 0) with
    // H = -Omega0 k_d (vx, vy); flapping adds 4 (-k_flap Omega0) (vy, -vx, 0); the lift is symmetric.
    const double h = aero.rotor_hub_height_m, kd = aero.rotor_drag_kg_per_rad, kfl = aero.flapping_kgm_per_rad;
    const double Hx = -Omega0 * kd * vx, Hy = -Omega0 * kd * vy;
    const double Mx = 4.0 * h * -Hy - 4.0 * kfl * Omega0 * vy;
    const double My = 4.0 * h * Hx + 4.0 * kfl * Omega0 * vx;
    EXPECT_NEAR(dx(state_index::w + 0), Mx / model.inertia_kgm2(0), 1e-12) << yaw;
    EXPECT_NEAR(dx(state_index::w + 1), My / model.inertia_kgm2(1), 1e-12) << yaw;
    EXPECT_NEAR(dx(state_index::w + 2), 0.0, 1e-12) << yaw;
    EXPECT_GT(std::abs(Mx), 1e-4);  // the moments are not zero by accident
    EXPECT_GT(std::abs(My), 1e-4);
  }
}

TEST(RotorAerodynamics, RollRateGivesTheAnalyticRollDamping) {
  // Plus layout (rotors at (d,0), (0,-d), (-d,0), (0,d)), hovering in still air at roll rate p.
  // omega x r_i = (0, -p h, p y_i), so H_i = (0, Omega k_d p h, -Omega k_z p y_i) and
  // M_x = sum y_i H_z,i - h H_y,i + flap = -Omega p (k_z sum y_i^2 + 4 k_d h^2) + 4 k_flap Omega p h,
  // with sum y_i^2 = 2 d^2.
  const double Omega0 = 650.0, p = 2.5;
  for (int variant = 0; variant < 2; ++variant) {
    RotorAerodynamics aero;
    aero.induced_inflow_kg_per_rad = 2.32e-4;
    if (variant == 1) aero = all_on();
    const PlantModel model = model_with(aero, RotorLayout::plus, 0.0);
    const double d = model.rotors.arm_m, h = aero.rotor_hub_height_m;
    PlantState<double> x = state_at_rest<double>(Eigen::Vector3d(0, 0, 1), Eigen::Vector4d::Constant(Omega0));
    rates_B(x) = Eigen::Vector3d(p, 0.0, 0.0);
    PlantInput<double> u;
    u.rotor_speed_cmd_radps = Eigen::Vector4d::Constant(Omega0);
    const double Mx = -Omega0 * p * (aero.induced_inflow_kg_per_rad * 2.0 * d * d + 4.0 * aero.rotor_drag_kg_per_rad * h * h) +
                      4.0 * aero.flapping_kgm_per_rad * Omega0 * p * h;
    const PlantState<double> dx = plant_derivative<double>(model, x, u);
    EXPECT_NEAR(dx(state_index::w + 0), Mx / model.inertia_kgm2(0), 1e-12) << variant;
    EXPECT_NEAR(dx(state_index::w + 1), 0.0, 1e-12) << variant;
    EXPECT_NEAR(dx(state_index::w + 2), 0.0, 1e-12) << variant;
    if (variant == 0) {
      EXPECT_NEAR(Mx, -2.0 * d * d * 2.32e-4 * Omega0 * p, 1e-15);
    }
    EXPECT_LT(Mx, -1e-3);  // damping: opposes the rate
    // Side force from the hub height, 4 Omega k_d p h, and lift 4 k_h p^2 h^2 on top of the thrust.
    const double Fy = 4.0 * Omega0 * aero.rotor_drag_kg_per_rad * p * h;
    const double Fz = 4.0 * model.thrust_coefficient * Omega0 * Omega0 + 4.0 * aero.translational_lift_kg_per_m * p * p * h * h;
    EXPECT_NEAR(dx(state_index::v + 1), Fy / model.mass_kg, 1e-12) << variant;
    EXPECT_NEAR(dx(state_index::v + 2), Fz / model.mass_kg - model.gravity_mps2, 1e-12) << variant;
  }
}

TEST(RotorAerodynamics, FrameDragMatchesAHandComputation) {
  RotorAerodynamics aero;
  aero.parasitic_drag_kg_per_m = Eigen::Vector3d(0.02, 0.03, 0.05);
  const PlantModel model = model_with(aero, RotorLayout::x, 0.0);
  PlantState<double> x = state_at_rest<double>(Eigen::Vector3d(0, 0, 1), Eigen::Vector4d::Constant(600.0));
  velocity_W(x) = Eigen::Vector3d(3.0, -2.0, 1.0);
  PlantInput<double> u;
  u.rotor_speed_cmd_radps = Eigen::Vector4d::Constant(600.0);
  u.wind_W_mps = Eigen::Vector3d(1.0, 1.0, 0.0);
  // Level: v_b = v - v_wind = (2, -3, 1), |v_b| = sqrt(14); D = -sqrt(14) (0.04, -0.09, 0.05).
  const double s14 = std::sqrt(14.0);
  const PlantState<double> dx = plant_derivative<double>(model, x, u);
  const double m = model.mass_kg, T = 4.0 * model.thrust_coefficient * 600.0 * 600.0;
  EXPECT_NEAR(dx(state_index::v + 0), -s14 * 0.04 / m, 1e-13);
  EXPECT_NEAR(dx(state_index::v + 1), s14 * 0.09 / m, 1e-13);
  EXPECT_NEAR(dx(state_index::v + 2), (T - s14 * 0.05) / m - model.gravity_mps2, 1e-13);
  EXPECT_NEAR(rates_B(dx).norm(), 0.0, 1e-13);  // at the centre of mass: no moment
}

// The Jacobian of the right-hand side with respect to the state, by Jets and by central differences.
void expect_jet_matches_central_differences(const PlantModel& model, const PlantState<double>& x0,
                                            const PlantInput<double>& u0) {
  PlantState<Jet> xj;
  for (int i = 0; i < kStateSize; ++i) xj(i) = Jet(x0(i), i);
  PlantInput<Jet> uj;
  uj.rotor_speed_cmd_radps = u0.rotor_speed_cmd_radps.cast<Jet>();
  uj.force_ext_W_N = u0.force_ext_W_N.cast<Jet>();
  uj.torque_ext_B_Nm = u0.torque_ext_B_Nm.cast<Jet>();
  uj.wind_W_mps = u0.wind_W_mps.cast<Jet>();
  const PlantState<Jet> dxj = plant_derivative<Jet>(model, xj, uj);
  for (int c = 0; c < kStateSize; ++c) {
    const double h = 1e-6 * std::max(1.0, std::abs(x0(c)));
    PlantState<double> xp = x0, xm = x0;
    xp(c) += h;
    xm(c) -= h;
    const PlantState<double> fd = (plant_derivative<double>(model, xp, u0) - plant_derivative<double>(model, xm, u0)) / (2.0 * h);
    for (int r = 0; r < kStateSize; ++r) {
      ASSERT_TRUE(std::isfinite(dxj(r).v(c))) << "d f_" << r << " / d x_" << c;
      EXPECT_NEAR(dxj(r).v(c), fd(r), 1e-6 * std::max(1.0, std::abs(fd(r)))) << "d f_" << r << " / d x_" << c;
    }
  }
}

TEST(RotorAerodynamics, JetDerivativesMatchCentralDifferences) {
  std::mt19937 rng(11);
  const PlantModel on = model_with(all_on(), RotorLayout::x, 0.02);
  const PlantModel off = model_with(RotorAerodynamics{}, RotorLayout::x, 0.02);
  for (int k = 0; k < 5; ++k) {
    const Point p = random_point(rng);
    expect_jet_matches_central_differences(on, p.x, p.u);
    // The aerodynamics change the Jacobian (so the comparison covers the new terms).
    PlantState<Jet> xj;
    for (int i = 0; i < kStateSize; ++i) xj(i) = Jet(p.x(i), i);
    PlantInput<Jet> uj;
    uj.rotor_speed_cmd_radps = p.u.rotor_speed_cmd_radps.cast<Jet>();
    uj.wind_W_mps = p.u.wind_W_mps.cast<Jet>();
    const PlantState<Jet> a = plant_derivative<Jet>(on, xj, uj), b = plant_derivative<Jet>(off, xj, uj);
    double diff = 0.0;
    for (int r = 0; r < kStateSize; ++r) diff = std::max(diff, (a(r).v - b(r).v).lpNorm<Eigen::Infinity>());
    EXPECT_GT(diff, 1e-4) << k;
  }
}

TEST(RotorAerodynamics, JetDerivativesStayFiniteAtZeroAirspeed) {
  // v = v_wind: |v_b| = 0, where sqrt would give inf * 0 = NaN derivatives without the guard. The
  // frame drag is O(|v_b|^2), so its exact derivative there is 0 and the central difference agrees.
  const PlantModel on = model_with(all_on(), RotorLayout::x, 0.02);
  PlantState<double> x = state_at_rest<double>(Eigen::Vector3d(0, 0, 1), Eigen::Vector4d::Constant(620.0));
  velocity_W(x) = Eigen::Vector3d(1.0, -0.5, 0.25);
  PlantInput<double> u;
  u.rotor_speed_cmd_radps = Eigen::Vector4d::Constant(640.0);
  u.wind_W_mps = Eigen::Vector3d(1.0, -0.5, 0.25);
  expect_jet_matches_central_differences(on, x, u);
}

TEST(RotorAerodynamics, FloatAgreesWithDouble) {
  std::mt19937 rng(3);
  const PlantModel on = model_with(all_on(), RotorLayout::x, 0.02);
  const Point p = random_point(rng);
  PlantInput<float> uf;
  uf.rotor_speed_cmd_radps = p.u.rotor_speed_cmd_radps.cast<float>();
  uf.wind_W_mps = p.u.wind_W_mps.cast<float>();
  PlantInput<double> ud;
  ud.rotor_speed_cmd_radps = p.u.rotor_speed_cmd_radps;
  ud.wind_W_mps = p.u.wind_W_mps;
  const PlantState<float> f = plant_derivative<float>(on, p.x.cast<float>(), uf);
  const PlantState<double> d = plant_derivative<double>(on, p.x, ud);
  for (int r = 0; r < kStateSize; ++r) EXPECT_NEAR(f(r), d(r), 1e-4 * std::max(1.0, std::abs(d(r)))) << r;
}

}  // namespace
}  // namespace quadtune
