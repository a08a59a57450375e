// The plant against analytic solutions and conservation laws (docs/plant.md §2).
#include <gtest/gtest.h>

#include <cmath>

#include "quadtune/plant/rk4.hpp"
#include "test_support.hpp"

namespace quadtune {
namespace {

using test::synthetic_airframe;

PlantState<double> fly(const PlantModel& model, PlantState<double> x, const PlantInput<double>& u, double duration_s,
                       double dt, int substeps) {
  const long n = std::lround(duration_s / dt);
  for (long k = 0; k < n; ++k) rk4_advance(model, x, u, dt, substeps);
  return x;
}

TEST(PlantPhysics, HoverAtTheAnalyticRotorSpeedStaysPut) {
  for (RotorLayout layout : {RotorLayout::plus, RotorLayout::x}) {
    const Airframe airframe = synthetic_airframe(layout);
    const PlantModel model = PlantModel::from_airframe(airframe);
    const double hover = std::sqrt(airframe.mass_kg * airframe.gravity_mps2 / (4.0 * airframe.thrust_coefficient));
    EXPECT_DOUBLE_EQ(hover, airframe.hover_rotor_speed_radps());
    PlantInput<double> u;
    u.rotor_speed_cmd_radps.setConstant(hover);
    const Eigen::Vector3d p0(1.0, -2.0, 3.0);
    const PlantState<double> x =
        fly(model, state_at_rest<double>(p0, Eigen::Vector4d::Constant(hover)), u, 10.0, 1e-3, 1);
    EXPECT_LT((position_W(x) - p0).norm(), 1e-9) << to_string(layout);
    EXPECT_LT(rates_B(x).norm(), 1e-12);
  }
}

TEST(PlantPhysics, FreeFallWithRotorsOffIsHalfGTSquared) {
  Airframe airframe = synthetic_airframe();
  airframe.gravity_mps2 = 9.8;  // the paper's value: gravity is a parameter, not a constant
  const PlantModel model = PlantModel::from_airframe(airframe);
  PlantInput<double> u;  // rotors commanded to 0 and at 0
  const double t = 2.5;
  const PlantState<double> x = fly(model, state_at_rest<double>(Eigen::Vector3d::Zero(), Eigen::Vector4d::Zero()), u, t, 1e-3, 1);
  EXPECT_NEAR(x(2), -0.5 * 9.8 * t * t, 1e-9);
  EXPECT_NEAR(x(5), -9.8 * t, 1e-9);
  EXPECT_NEAR(x(0), 0.0, 1e-15);
}

TEST(PlantPhysics, ExternalForceAcceleratesAsNewtonSays) {
  const Airframe airframe = synthetic_airframe();
  const PlantModel model = PlantModel::from_airframe(airframe);
  PlantInput<double> u;
  u.force_ext_W_N = Eigen::Vector3d(0.6, -1.2, airframe.mass_kg * airframe.gravity_mps2);  // z cancels gravity
  const double t = 3.0;
  const PlantState<double> x = fly(model, state_at_rest<double>(Eigen::Vector3d::Zero(), Eigen::Vector4d::Zero()), u, t, 1e-3, 1);
  EXPECT_NEAR(x(0), 0.5 * 0.6 / 1.2 * t * t, 1e-9);
  EXPECT_NEAR(x(1), -0.5 * 1.2 / 1.2 * t * t, 1e-9);
  EXPECT_NEAR(x(2), 0.0, 1e-9);
}

TEST(PlantPhysics, PureTorqueGivesTheAnalyticAngularAcceleration) {
  const Airframe airframe = synthetic_airframe();
  const PlantModel model = PlantModel::from_airframe(airframe);
  for (int axis = 0; axis < 3; ++axis) {
    PlantInput<double> u;
    u.torque_ext_B_Nm(axis) = 0.02;
    const double alpha = 0.02 / airframe.inertia_kgm2(axis);
    const PlantState<double> x0 = state_at_rest<double>(Eigen::Vector3d::Zero(), Eigen::Vector4d::Zero());
    EXPECT_NEAR(plant_derivative<double>(model, x0, u)(state_index::w + axis), alpha, 1e-12);
    const double t = 0.5;
    const PlantState<double> x = fly(model, x0, u, t, 1e-3, 1);
    EXPECT_NEAR(x(state_index::w + axis), alpha * t, 1e-10) << "axis " << axis;
    // Rotation about a fixed principal axis by angle alpha t^2 / 2: q = (cos(a/2), sin(a/2) e_axis).
    const double angle = 0.5 * alpha * t * t;
    EXPECT_NEAR(x(state_index::q), std::cos(angle / 2.0), 1e-9);
    EXPECT_NEAR(x(state_index::q + 1 + axis), std::sin(angle / 2.0), 1e-9);
  }
}

TEST(PlantPhysics, TorqueFreeBodyConservesAngularMomentumAndEnergy) {
  const Airframe airframe = synthetic_airframe();
  const PlantModel model = PlantModel::from_airframe(airframe);
  const Eigen::Vector3d I = airframe.inertia_kgm2;
  PlantState<double> x = state_at_rest<double>(Eigen::Vector3d::Zero(), Eigen::Vector4d::Zero());
  rates_B(x) = Eigen::Vector3d(2.0, -1.0, 3.0);  // distinct moments: the body tumbles
  auto momentum_W = [&](const PlantState<double>& s) {
    return Eigen::Vector3d(rotation_WB<double>(quaternion_WB(s)) * I.cwiseProduct(rates_B(s)));
  };
  auto energy = [&](const PlantState<double>& s) { return 0.5 * rates_B(s).dot(I.cwiseProduct(rates_B(s))); };
  const Eigen::Vector3d L0 = momentum_W(x);
  const double E0 = energy(x);
  PlantInput<double> u;
  double max_quaternion_error = 0.0, max_orthonormality_error = 0.0;
  for (int k = 0; k < 10000; ++k) {
    rk4_advance(model, x, u, 1e-3, 2);
    max_quaternion_error = std::max(max_quaternion_error, std::abs(quaternion_WB(x).norm() - 1.0));
    const Eigen::Matrix3d R = rotation_WB<double>(quaternion_WB(x));
    max_orthonormality_error = std::max(max_orthonormality_error, (R.transpose() * R - Eigen::Matrix3d::Identity()).norm());
  }
  EXPECT_GT((rates_B(x) - Eigen::Vector3d(2.0, -1.0, 3.0)).norm(), 0.1) << "the body should have tumbled";
  EXPECT_LT((momentum_W(x) - L0).norm() / L0.norm(), 1e-9);
  EXPECT_LT(std::abs(energy(x) - E0) / E0, 1e-9);
  EXPECT_LT(max_quaternion_error, 1e-14);
  EXPECT_LT(max_orthonormality_error, 1e-13);
}

TEST(PlantPhysics, MotorLagFollowsTheFirstOrderStepResponse) {
  const double tau = 0.025;
  const PlantModel model = PlantModel::from_airframe(synthetic_airframe(RotorLayout::x, tau));
  PlantInput<double> u;
  u.rotor_speed_cmd_radps = Eigen::Vector4d(500.0, 600.0, 700.0, 2000.0);  // the last one clips at 1200
  PlantState<double> x = state_at_rest<double>(Eigen::Vector3d::Zero(), Eigen::Vector4d::Zero());
  for (int k = 1; k <= 200; ++k) {
    rk4_advance(model, x, u, 1e-3, 1);
    const double t = k * 1e-3;
    const Eigen::Vector4d target(500.0, 600.0, 700.0, 1200.0);
    for (int i = 0; i < 4; ++i)
      ASSERT_NEAR(x(state_index::rotor + i), target(i) * (1.0 - std::exp(-t / tau)), 1e-7 * target(i)) << "t " << t;
  }
}

TEST(PlantPhysics, IdealMotorsJumpToTheClippedCommand) {
  const PlantModel model = PlantModel::from_airframe(synthetic_airframe(RotorLayout::x, 0.0));
  PlantInput<double> u;
  u.rotor_speed_cmd_radps = Eigen::Vector4d(-5.0, 100.0, 300.0, 5000.0);
  PlantState<double> x = state_at_rest<double>(Eigen::Vector3d::Zero(), Eigen::Vector4d::Zero());
  rk4_advance(model, x, u, 1e-3, 1);
  EXPECT_EQ(rotor_speeds(x), Eigen::Vector4d(0.0, 100.0, 300.0, 1200.0));
}

TEST(PlantPhysics, LinearDragRelaxesTheVelocityToTheWind) {
  Airframe airframe = synthetic_airframe();
  airframe.drag_coefficient_B_Nspm = Eigen::Vector3d::Constant(0.3);  // isotropic: R K R^T = K
  const PlantModel model = PlantModel::from_airframe(airframe);
  PlantInput<double> u;
  u.force_ext_W_N = Eigen::Vector3d(0.0, 0.0, airframe.mass_kg * airframe.gravity_mps2);
  u.wind_W_mps = Eigen::Vector3d(1.0, 0.5, 0.0);
  PlantState<double> x = state_at_rest<double>(Eigen::Vector3d::Zero(), Eigen::Vector4d::Zero());
  velocity_W(x) = Eigen::Vector3d(3.0, 0.0, -1.0);
  const double t = 2.0;
  x = fly(model, x, u, t, 1e-3, 1);
  const double decay = std::exp(-0.3 * t / airframe.mass_kg);
  const Eigen::Vector3d expected = u.wind_W_mps + (Eigen::Vector3d(3.0, 0.0, -1.0) - u.wind_W_mps) * decay;
  EXPECT_LT((velocity_W(x) - expected).norm(), 1e-10);
}

TEST(PlantPhysics, PlusAllocationIsThePapersEquationTen) {
  Airframe paper = synthetic_airframe(RotorLayout::plus);
  paper.thrust_coefficient = 0.1;
  paper.torque_coefficient = 1.0;
  paper.rotors.arm_m = 0.23;
  const Eigen::Matrix4d A = paper.rotors.allocation(0.1, 1.0);
  const double b = 0.1, k = 1.0, d = 0.23;
  Eigen::Matrix4d expected;  // rows U1..U4, columns Omega_1^2..Omega_4^2 (paper eq. 10)
  expected << b, b, b, b,
              0, -d * b, 0, d * b,
              -d * b, 0, d * b, 0,
              k, -k, k, -k;
  EXPECT_LT((A - expected).norm(), 1e-15);
  // The plant's wrench is the same allocation.
  const PlantModel model = PlantModel::from_airframe(paper);
  const Eigen::Vector4d Omega(4.0, 5.0, 6.0, 7.0);
  double thrust;
  Eigen::Vector3d torque;
  rotor_wrench<double>(model, Omega, thrust, torque);
  const Eigen::Vector4d U = expected * Omega.cwiseAbs2();
  EXPECT_NEAR(thrust, U(0), 1e-12);
  EXPECT_LT((torque - U.tail<3>()).norm(), 1e-12);
}

TEST(PlantPhysics, PlusAndXGiveTheSameThrustAndTheExpectedTorqueSigns) {
  for (RotorLayout layout : {RotorLayout::plus, RotorLayout::x}) {
    const Airframe airframe = synthetic_airframe(layout);
    const PlantModel model = PlantModel::from_airframe(airframe);
    const Eigen::Matrix<double, 2, 4> r = airframe.rotors.positions_B_m();
    auto wrench = [&](const Eigen::Vector4d& Omega) {
      double thrust;
      Eigen::Vector3d torque;
      rotor_wrench<double>(model, Omega, thrust, torque);
      return std::pair{thrust, torque};
    };
    const Eigen::Vector4d base = Eigen::Vector4d::Constant(600.0);
    EXPECT_NEAR(wrench(base).first, 4.0 * 6e-6 * 600.0 * 600.0, 1e-12) << to_string(layout);
    EXPECT_LT(wrench(base).second.norm(), 1e-12);
    Eigen::Vector4d left = base, front = base, cw = base;
    for (int i = 0; i < 4; ++i) {
      if (r(1, i) > 1e-9) left(i) += 10.0;
      if (r(0, i) > 1e-9) front(i) += 10.0;
      if (airframe.rotors.spin[static_cast<std::size_t>(i)] == RotorSpin::cw) cw(i) += 10.0;
    }
    EXPECT_GT(wrench(left).second(0), 0.0) << "left rotors faster: roll right-wing-down is +x";
    EXPECT_LT(wrench(front).second(1), 0.0) << "front rotors faster: nose up is -y";
    EXPECT_GT(wrench(cw).second(2), 0.0) << "clockwise rotors faster: their reaction yaws the body +z";
    EXPECT_NEAR(wrench(left).second(1), 0.0, 1e-12);
    EXPECT_NEAR(wrench(front).second(0), 0.0, 1e-12);
  }
}

}  // namespace
}  // namespace quadtune
