// Integrator agreement and order: RK4 against CVODE on an aggressive open-loop manoeuvre, and
// RK4's fourth-order convergence (docs/plant.md §4 says why we keep this test).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "quadtune/plant/cvode_integrator.hpp"
#include "quadtune/io/problem_file.hpp"
#include "quadtune/runtime/gain_set_file.hpp"
#include "quadtune/sim/open_loop.hpp"
#include "quadtune/sim/simulation.hpp"
#include "test_support.hpp"

namespace quadtune {
namespace {

// Doublets in roll, pitch and yaw and a climb, with commands changing every 50 ms: about
// 10 rad/s of body rate and tens of degrees of tilt within 5 s.
RotorCommandSchedule aggressive_manoeuvre(double hover) {
  RotorCommandSchedule s;
  for (int k = 0; k <= 100; ++k) {
    const double t = 0.05 * k;
    const double roll = 25.0 * std::sin(2.1 * t), pitch = 20.0 * std::sin(1.3 * t + 0.4), yaw = 60.0 * std::cos(0.9 * t);
    const double climb = 30.0 * std::sin(0.7 * t);
    // x layout: 1 front-right, 2 back-left, 3 front-left, 4 back-right; 1, 2 ccw and 3, 4 cw.
    s.time_s.push_back(t);
    s.speed_radps.emplace_back(hover + climb - roll + pitch + yaw, hover + climb + roll - pitch + yaw,
                               hover + climb + roll + pitch - yaw, hover + climb - roll - pitch - yaw);
  }
  return s;
}

double attitude_error_rad(const PlantState<double>& a, const PlantState<double>& b) {
  const Eigen::Quaterniond qa(a(6), a(7), a(8), a(9)), qb(b(6), b(7), b(8), b(9));
  return qa.angularDistance(qb);
}

struct Flight {
  PlantState<double> final_state;
  double max_rate_radps = 0.0;
  double max_tilt_rad = 0.0;
};

Flight fly(PlantIntegrator& integrator, double hover, double duration_s, double rate_hz) {
  FlightTiming timing{rate_hz, duration_s};
  const OpenLoopTrace trace = fly_open_loop(state_at_rest<double>(Eigen::Vector3d::Zero(), Eigen::Vector4d::Constant(hover)),
                                            aggressive_manoeuvre(hover), timing, integrator);
  Flight f;
  f.final_state = trace.state.back();
  for (const auto& x : trace.state) {
    f.max_rate_radps = std::max(f.max_rate_radps, rates_B(x).norm());
    f.max_tilt_rad = std::max(f.max_tilt_rad, std::acos(std::min(1.0, rotation_WB<double>(quaternion_WB(x))(2, 2))));
  }
  return f;
}

TEST(Integrators, Rk4AndCvodeAgreeOnAnAggressiveManoeuvre) {
  const Airframe airframe = test::synthetic_airframe(RotorLayout::x, 0.02);
  const PlantModel model = PlantModel::from_airframe(airframe);
  const double hover = airframe.hover_rotor_speed_radps();
  Rk4Integrator rk4(model, 4);
  IntegratorOptions options;
  options.method = IntegratorMethod::cvode;
  options.cvode_rtol = 1e-11;
  options.cvode_atol = 1e-12;
  CvodeIntegrator cvode(model, options);
  const Flight a = fly(rk4, hover, 5.0, 1000.0);
  const Flight b = fly(cvode, hover, 5.0, 1000.0);
  EXPECT_GT(a.max_rate_radps, 3.0) << "the manoeuvre should be aggressive";
  EXPECT_GT(a.max_tilt_rad, 0.5);
  EXPECT_LT((position_W(a.final_state) - position_W(b.final_state)).norm(), 1e-6);
  EXPECT_LT(attitude_error_rad(a.final_state, b.final_state), 1e-6);
  EXPECT_GT(cvode.stats().steps, 5000) << "CVODE is re-initialised and steps at least once per tick";
}

TEST(Integrators, CvodeBdfAgreesWithAdams) {
  const Airframe airframe = test::synthetic_airframe(RotorLayout::x, 0.02);
  const PlantModel model = PlantModel::from_airframe(airframe);
  IntegratorOptions options;
  options.method = IntegratorMethod::cvode;
  options.cvode_rtol = 1e-10;
  options.cvode_atol = 1e-12;
  CvodeIntegrator adams(model, options);
  options.cvode_multistep = CvodeMultistep::bdf;
  CvodeIntegrator bdf(model, options);
  const double hover = airframe.hover_rotor_speed_radps();
  const Flight a = fly(adams, hover, 2.0, 500.0), b = fly(bdf, hover, 2.0, 500.0);
  EXPECT_LT((position_W(a.final_state) - position_W(b.final_state)).norm(), 1e-6);
}

TEST(Integrators, Rk4ConvergesAtFourthOrder) {
  const Airframe airframe = test::synthetic_airframe(RotorLayout::x, 0.02);
  const PlantModel model = PlantModel::from_airframe(airframe);
  const double hover = airframe.hover_rotor_speed_radps();
  // 50 Hz control periods split into 2^j RK4 steps; the reference uses 256.
  auto final_state = [&](int substeps) {
    Rk4Integrator rk4(model, substeps);
    return fly(rk4, hover, 2.0, 50.0).final_state;
  };
  const PlantState<double> reference = final_state(256);
  std::vector<double> errors;
  for (int substeps : {4, 8, 16}) errors.push_back((final_state(substeps) - reference).norm());
  for (std::size_t i = 0; i + 1 < errors.size(); ++i) {
    const double ratio = errors[i] / errors[i + 1];
    std::printf("RK4 error ratio %.3f (substeps %d -> %d)\n", ratio, 4 << i, 8 << i);
    EXPECT_GT(ratio, 14.0) << "error ratio " << ratio << " when the step halves";
    EXPECT_LT(ratio, 18.0) << "error ratio " << ratio << " when the step halves";
  }
}

// The default integrator (RK4, one step per 1 kHz control tick) against a tight reference (RK4 at
// 32 steps per tick, itself checked against CVODE at rtol 1e-12), in closed loop: the shipped
// default problem's 10 s flight with its tuned gains under its scenario. The largest position
// difference over the whole flight is the global error validate's metrics carry. Measured:
// 2.7e-11 m for RK4 x1 and 1.8e-8 m for CVODE at 1e-12, which is re-initialised at every tick and
// accumulates its local error over 10000 ticks (docs/plant.md §4.1). The bounds sit near these.
TEST(Integrators, TheDefaultKeepsTheGlobalErrorOfATenSecondFlightBelowAMicrometre) {
  Problem problem = load_problem(test::source_path("problems/paper.json"));
  const GainSet gains = load_gain_set(test::source_path("results/paper/gains.json"));
  ASSERT_EQ(problem.timing.duration_s, 10.0);
  ASSERT_EQ(problem.integrator.method, IntegratorMethod::rk4);
  ASSERT_EQ(problem.integrator.rk4_substeps, 1);
  const Scenario scenario = Scenario::realise(problem.scenario);
  auto positions = [&](const IntegratorOptions& options) {
    Problem p = problem;
    p.integrator = options;
    std::vector<Eigen::Vector3d> out;
    for (const auto& x : simulate_flight(p, gains, scenario).record.state) out.push_back(position_W(x));
    return out;
  };
  auto max_difference = [](const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b) {
    EXPECT_EQ(a.size(), b.size());
    double d = 0.0;
    for (std::size_t k = 0; k < std::min(a.size(), b.size()); ++k) d = std::max(d, (a[k] - b[k]).norm());
    return d;
  };
  IntegratorOptions tight = problem.integrator;
  tight.rk4_substeps = 32;
  IntegratorOptions cvode = problem.integrator;
  cvode.method = IntegratorMethod::cvode;
  cvode.cvode_rtol = 1e-12;
  cvode.cvode_atol = 1e-14;
  const auto reference = positions(tight);
  const double rk4_error = max_difference(positions(problem.integrator), reference);
  const double cvode_error = max_difference(positions(cvode), reference);
  std::printf("global position error over 10 s: RK4 x1 %.3g m, CVODE 1e-12 %.3g m (against RK4 x32)\n", rk4_error,
              cvode_error);
  EXPECT_LT(rk4_error, 1e-10);
  EXPECT_LT(cvode_error, 1e-7);  // the reference itself, from an independent integrator
}

}  // namespace
}  // namespace quadtune
