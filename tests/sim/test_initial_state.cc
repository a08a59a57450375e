// The start on the reference (docs/plant.md §7), checked against attitudes built by hand:
//   position mode, a circle: p, v from the circle's formula; the body z axis along a = p_ddot + g e3,
//     the body x axis normal to Rz(psi) e2 (the Z-Y-X yaw psi), the body rates the vee of
//     R^T dR/dt by central differences of that hand-built R(t); the rotor speeds carry m |a|.
//   attitude mode, sines: the Euler angles of the reference, the body rates from central
//     differences of R(t) = Rz(psi) Ry(theta) Rx(phi) of the reference's analytic angles, the thrust
//     m (g + z_ddot) / (cos phi cos theta).
// And at_rest as before: level, still, at hover.
#include <gtest/gtest.h>

#include <cmath>

#include "test_flights.hpp"

namespace quadtune {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

Vector3d vee(const Matrix3d& S) { return {S(2, 1), S(0, 2), S(1, 0)}; }

// Omega from R(t) by central differences: vee(R(0)^T (R(h) - R(-h)) / (2 h)).
template <typename RotationAt>
Vector3d body_rates_by_differences(RotationAt&& R_at, double h = 1e-5) {
  return vee(R_at(0.0).transpose() * (R_at(h) - R_at(-h)) / (2.0 * h));
}

double rotor_thrust_N(const PlantModel& m, const PlantState<double>& x) {
  double thrust = 0.0;
  for (int i = 0; i < 4; ++i) thrust += m.thrust_coefficient * m.motor_efficiency(i) * rotor_speeds(x)(i) * rotor_speeds(x)(i);
  return thrust;
}

struct Fixture {
  PlantModel plant = PlantModel::from_airframe(test::shipped_airframe("crazyflie2"));
  Scenario scenario = Scenario::nominal();
};

TEST(InitialState, OnACircleMovesWithTheFlatOutputs) {
  Fixture f;
  const double r = 0.8, w = 1.3, phase = 0.4;
  const Vector3d c(0.2, -0.1, 1.5);
  CirclePath circle;
  circle.center_W_m = c;
  circle.radius_m = r;
  circle.angular_rate_radps = w;
  circle.phase_rad = phase;
  const PathReference reference(circle, SinesSignal{0.3, {SineTerm{0.5, 0.9, 0.0}}});  // yaw 0.3 + 0.5 sin(0.9 t)
  ClosedLoopSetup setup{&f.plant, &f.scenario, &reference, FlightMode::position, FlightTiming{1000.0, 1.0}, {},
                        FlightStart::on_reference};
  const PlantState<double> x = initial_state(setup);

  const double g = f.plant.gravity_mps2;
  const auto accel = [&](double t) {  // a = p_ddot + g e3, by hand
    return Vector3d(-r * w * w * std::cos(w * t + phase), -r * w * w * std::sin(w * t + phase), g);
  };
  // b3 along a; b1 = y_c x b3 with y_c = Rz(psi) e2 (the Z-Y-X yaw psi keeps b1 normal to y_c); b2 = b3 x b1
  const auto R_at = [&](double t) {
    const double psi = 0.3 + 0.5 * std::sin(0.9 * t);
    const Vector3d b3 = accel(t).normalized();
    const Vector3d b1 = Vector3d(-std::sin(psi), std::cos(psi), 0.0).cross(b3).normalized();
    Matrix3d R;
    R << b1, b3.cross(b1), b3;
    return R;
  };
  EXPECT_LT((position_W(x) - (c + r * Vector3d(std::cos(phase), std::sin(phase), 0.0))).norm(), 1e-15);
  EXPECT_LT((velocity_W(x) - r * w * Vector3d(-std::sin(phase), std::cos(phase), 0.0)).norm(), 1e-15);
  EXPECT_LT((rotation_WB<double>(quaternion_WB(x)) - R_at(0.0)).norm(), 1e-14);
  const Vector3d rates = body_rates_by_differences(R_at);
  EXPECT_GT(rates.norm(), 0.05);  // the circle turns the thrust vector: a real check
  EXPECT_LT((rates_B(x) - rates).norm(), 1e-9) << rates_B(x).transpose() << " vs " << rates.transpose();
  EXPECT_NEAR(rotor_thrust_N(f.plant, x), f.plant.mass_kg * accel(0.0).norm(), 1e-12);
  EXPECT_EQ(rotor_speeds(x)(0), rotor_speeds(x)(3));
}

TEST(InitialState, InAttitudeModeTakesTheReferenceAnglesAndRates) {
  Fixture f;
  // z = 1 + 0.3 sin(2t + 0.5), roll = 0.4 sin(t + 0.3), pitch = -0.2 sin(1.5 t + 1), yaw = 0.5 + 0.6 sin(0.7 t + 0.2)
  const ChannelReference reference({SinesSignal{1.0, {SineTerm{0.3, 2.0, 0.5}}}, SinesSignal{0.0, {SineTerm{0.4, 1.0, 0.3}}},
                                    SinesSignal{0.0, {SineTerm{-0.2, 1.5, 1.0}}}, SinesSignal{0.5, {SineTerm{0.6, 0.7, 0.2}}}});
  ClosedLoopSetup setup{&f.plant, &f.scenario, &reference, FlightMode::attitude, FlightTiming{1000.0, 1.0}, {},
                        FlightStart::on_reference};
  const PlantState<double> x = initial_state(setup);
  const auto euler = [](double t) {
    return Vector3d(0.4 * std::sin(t + 0.3), -0.2 * std::sin(1.5 * t + 1.0), 0.5 + 0.6 * std::sin(0.7 * t + 0.2));
  };
  const auto R_at = [&](double t) {
    const Vector3d e = euler(t);
    return Matrix3d(Eigen::AngleAxisd(e(2), Vector3d::UnitZ()) * Eigen::AngleAxisd(e(1), Vector3d::UnitY()) *
                    Eigen::AngleAxisd(e(0), Vector3d::UnitX()));
  };
  EXPECT_LT((position_W(x) - Vector3d(0.0, 0.0, 1.0 + 0.3 * std::sin(0.5))).norm(), 1e-15);
  EXPECT_LT((velocity_W(x) - Vector3d(0.0, 0.0, 0.6 * std::cos(0.5))).norm(), 1e-15);
  EXPECT_LT((rotation_WB<double>(quaternion_WB(x)) - R_at(0.0)).norm(), 1e-14);
  EXPECT_LT((rates_B(x) - body_rates_by_differences(R_at)).norm(), 1e-9);
  const Vector3d e0 = euler(0.0);
  const double z_ddot = -1.2 * std::sin(0.5);
  EXPECT_NEAR(rotor_thrust_N(f.plant, x),
              f.plant.mass_kg * (f.plant.gravity_mps2 + z_ddot) / (std::cos(e0(0)) * std::cos(e0(1))), 1e-12);
}

TEST(InitialState, AtRestIsLevelStillAndAtHover) {
  Fixture f;
  const ChannelReference reference({SinesSignal{1.0, {SineTerm{0.3, 2.0, 0.5}}}, SinesSignal{0.0, {SineTerm{0.4, 1.0, 0.3}}},
                                    HoldSignal{0.0}, HoldSignal{0.7}});
  ClosedLoopSetup setup{&f.plant, &f.scenario, &reference, FlightMode::attitude, FlightTiming{1000.0, 1.0}, {}};
  const PlantState<double> x = initial_state(setup);
  EXPECT_EQ(velocity_W(x), Vector3d::Zero());
  EXPECT_EQ(rates_B(x), Vector3d::Zero());
  EXPECT_LT((rotation_WB<double>(quaternion_WB(x)) - Matrix3d(Eigen::AngleAxisd(0.7, Vector3d::UnitZ()))).norm(), 1e-15);
  EXPECT_NEAR(rotor_thrust_N(f.plant, x), f.plant.mass_kg * f.plant.gravity_mps2, 1e-12);
}

// Flown 0.3 s with the hand-chosen starting gains: started on the reference, the largest position
// error is a seventh of the at-rest start's.
TEST(InitialState, OnTheReferenceTheCircleStartsWithoutATransient) {
  const Airframe airframe = test::shipped_airframe("crazyflie2");
  const GainSet gains = starting_gain_set(airframe, ControllerType::nntsmc, FlightMode::position, 1000.0);
  CirclePath circle;
  circle.center_W_m = Vector3d(0.0, 0.0, 1.0);
  circle.radius_m = 0.5;
  circle.angular_rate_radps = 1.0;
  const PathReference reference(circle, HoldSignal{0.0});
  const Scenario nominal = Scenario::nominal();
  const PlantModel plant = PlantModel::from_airframe(airframe);
  double worst[2] = {0.0, 0.0};
  for (int start = 0; start < 2; ++start) {
    ClosedLoopSetup setup{&plant, &nominal, &reference, FlightMode::position, FlightTiming{1000.0, 0.3}, {},
                          start == 0 ? FlightStart::at_rest : FlightStart::on_reference};
    QuadrotorController<double> controller(gains);
    fly_closed_loop<double>(
        setup, controller, initial_state(setup),
        [&](PlantState<double>& x, const PlantInput<double>& u, double, double dt) { rk4_advance(plant, x, u, dt, 1); },
        [&](const Tick<double>& tick) {
          worst[start] = std::max(worst[start], (position_W(tick.state) - tick.reference.value.head<3>()).norm());
        });
  }
  // Measured: 0.147 m at rest (the circle's 0.5 m/s runs away for a while), 0.019 m on the
  // reference (the controller's command filter and estimates still start from their initial values).
  EXPECT_GT(worst[0], 0.12);
  EXPECT_LT(worst[1], 0.025) << worst[1] << " vs " << worst[0];
}

}  // namespace
}  // namespace quadtune
