// One templated plant, three scalars: double, float and ceres::Jet agree, and the Jet derivative
// of one control period matches central finite differences.
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include "quadtune/plant/rk4.hpp"
#include "test_support.hpp"

namespace quadtune {
namespace {

constexpr int kInputs = kStateSize + 4;  // the state and the four rotor commands
using Jet = ceres::Jet<double, kInputs>;

// A generic point: tilted, moving, spinning, rotors between their limits, commands not at a limit.
Eigen::Matrix<double, kInputs, 1> generic_point() {
  PlantState<double> x;
  x << 0.3, -0.2, 1.5, 0.8, -0.4, 0.2, 0, 0, 0, 0, 1.2, -0.7, 0.9, 610.0, 590.0, 640.0, 575.0;
  quaternion_WB(x) = quaternion_from_euler_zyx(0.2, -0.15, 0.6);
  Eigen::Matrix<double, kInputs, 1> z;
  z << x, 650.0, 560.0, 620.0, 600.0;
  return z;
}

template <typename T>
PlantState<T> one_period(const PlantModel& model, const Eigen::Matrix<T, kInputs, 1>& z, double dt, int substeps) {
  PlantState<T> x = z.template head<kStateSize>();
  PlantInput<T> u;
  u.rotor_speed_cmd_radps = z.template tail<4>();
  u.force_ext_W_N = Vec3<T>(T(0.3), T(-0.1), T(0.2));
  u.torque_ext_B_Nm = Vec3<T>(T(0.01), T(0.0), T(-0.02));
  u.wind_W_mps = Vec3<T>(T(1.0), T(2.0), T(0.0));
  rk4_advance(model, x, u, dt, substeps);
  return x;
}

PlantModel test_model() {
  Airframe a = test::synthetic_airframe(RotorLayout::x, 0.02);
  a.drag_coefficient_B_Nspm = Eigen::Vector3d(0.1, 0.2, 0.3);
  PlantModel m = PlantModel::from_airframe(a);
  m.motor_efficiency = Eigen::Vector4d(1.0, 0.9, 1.0, 0.8);
  return m;
}

TEST(PlantScalars, JetDerivativeOfOneControlPeriodMatchesCentralDifferences) {
  const PlantModel model = test_model();
  const Eigen::Matrix<double, kInputs, 1> z0 = generic_point();
  Eigen::Matrix<Jet, kInputs, 1> z;
  for (int i = 0; i < kInputs; ++i) z(i) = Jet(z0(i), i);
  const PlantState<Jet> xj = one_period<Jet>(model, z, 1e-3, 2);

  Eigen::Matrix<double, kStateSize, kInputs> J_ad, J_fd;
  for (int r = 0; r < kStateSize; ++r) J_ad.row(r) = xj(r).v.transpose();
  for (int c = 0; c < kInputs; ++c) {
    const double h = 1e-6 * std::max(1.0, std::abs(z0(c)));
    Eigen::Matrix<double, kInputs, 1> zp = z0, zm = z0;
    zp(c) += h;
    zm(c) -= h;
    J_fd.col(c) = (one_period<double>(model, zp, 1e-3, 2) - one_period<double>(model, zm, 1e-3, 2)) / (2.0 * h);
  }
  const double scale = J_ad.cwiseAbs().maxCoeff();
  for (int r = 0; r < kStateSize; ++r)
    for (int c = 0; c < kInputs; ++c)
      EXPECT_NEAR(J_ad(r, c), J_fd(r, c), 1e-6 * std::max(std::abs(J_ad(r, c)), 1e-3 * scale))
          << "d x" << r << " / d z" << c;
  EXPECT_LT((J_ad - J_fd).norm() / J_ad.norm(), 1e-6);

  // The Jet's value part is the double computation.
  const PlantState<double> xd = one_period<double>(model, z0, 1e-3, 2);
  for (int r = 0; r < kStateSize; ++r) EXPECT_NEAR(xj(r).a, xd(r), 1e-12 * std::max(1.0, std::abs(xd(r))));
}

TEST(PlantScalars, FloatFlightStaysCloseToTheDoubleFlight) {
  const PlantModel model = test_model();
  const Eigen::Matrix<double, kInputs, 1> z0 = generic_point();
  PlantState<double> xd = z0.head<kStateSize>();
  PlantState<float> xf = xd.cast<float>();
  PlantInput<double> ud;
  PlantInput<float> uf;
  for (int k = 0; k < 1000; ++k) {  // 1 s at 1 kHz with a command that changes every 100 ms
    const double wobble = 15.0 * std::sin(0.1 * static_cast<double>(k / 100));
    ud.rotor_speed_cmd_radps = Eigen::Vector4d(650.0 + wobble, 640.0, 630.0 - wobble, 650.0);
    uf.rotor_speed_cmd_radps = ud.rotor_speed_cmd_radps.cast<float>();
    rk4_advance(model, xd, ud, 1e-3, 1);
    rk4_advance(model, xf, uf, 1e-3, 1);
  }
  const PlantState<double> xf_d = xf.cast<double>();
  EXPECT_LT((position_W(xd) - position_W(xf_d)).norm(), 1e-3);
  EXPECT_LT((quaternion_WB(xd) - quaternion_WB(xf_d)).norm(), 1e-4);
  EXPECT_LT((rates_B(xd) - rates_B(xf_d)).norm(), 1e-3);
  EXPECT_LT((rotor_speeds(xd) - rotor_speeds(xf_d)).norm(), 1e-2);
}

}  // namespace
}  // namespace quadtune
