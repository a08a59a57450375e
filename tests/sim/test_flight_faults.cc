// A numeric fault in a flight ends that flight with a recorded reason, never the run
// (sim/closed_loop.hpp): CVODE failing to advance (IntegratorFailure), a non-finite state, a
// runaway attitude. Each fault is planted through the advance step of a real closed loop.
#include <gtest/gtest.h>

#include <limits>

#include "quadtune/plant/cvode_integrator.hpp"
#include "test_flights.hpp"

namespace quadtune {
namespace {

struct Hover {
  Airframe airframe = test::shipped_airframe("paper");
  GainSet gains = starting_gain_set(airframe, ControllerType::nntsmc, FlightMode::attitude, 1000.0);
  PlantModel plant = PlantModel::from_airframe(airframe);
  Scenario scenario = Scenario::nominal();
  ChannelReference reference{{HoldSignal{1.0}, HoldSignal{0.0}, HoldSignal{0.0}, HoldSignal{0.0}}};
  ClosedLoopSetup setup{&plant, &scenario, &reference, FlightMode::attitude, FlightTiming{1000.0, 0.2}, {}};

  // Flies 0.2 s with RK4, handing the state after every advance to plant_fault(tick, x).
  template <typename Fault>
  FlightOutcome fly(Fault&& plant_fault) {
    QuadrotorController<double> controller(gains);
    long k = 0;
    return fly_closed_loop<double>(
        setup, controller, initial_state(setup),
        [&](PlantState<double>& x, const PlantInput<double>& u, double, double dt) {
          rk4_advance(plant, x, u, dt, 1);
          plant_fault(k++, x);
        },
        [](const Tick<double>&) {});
  }
};

TEST(FlightFaults, CvodeThatCannotAdvanceThrowsIntegratorFailure) {
  Hover h;
  IntegratorOptions options;
  options.method = IntegratorMethod::cvode;
  CvodeIntegrator cvode(h.plant, options);
  PlantState<double> x = initial_state(h.setup);
  PlantInput<double> u;
  u.rotor_speed_cmd_radps = rotor_speeds(x);
  cvode.advance(x, u, 0.0, 0.001);  // a good state advances
  x(state_index::p) = std::numeric_limits<double>::quiet_NaN();
  try {
    cvode.advance(x, u, 0.001, 0.001);
    ADD_FAILURE() << "CVODE advanced a NaN state";
  } catch (const IntegratorFailure& e) {
    EXPECT_EQ(std::string(e.what()).rfind("CVODE failed with flag -", 0), 0u) << e.what();
  }
}

TEST(FlightFaults, AnIntegratorFailureEndsTheFlightWithItsReason) {
  Hover h;
  const FlightOutcome o = h.fly([](long k, PlantState<double>&) {
    if (k == 50) throw IntegratorFailure("planted");
  });
  EXPECT_TRUE(o.crashed);
  EXPECT_EQ(o.crash_reason, "integrator failure: planted");
  EXPECT_DOUBLE_EQ(o.crash_time_s, 0.05);  // the advance from tick 50 failed
  EXPECT_EQ(o.ticks, 50);
}

TEST(FlightFaults, ANonFiniteStateEndsTheFlightAtTheNextTick) {
  Hover h;
  const FlightOutcome o = h.fly([](long k, PlantState<double>& x) {
    if (k == 20) x(state_index::v + 2) = std::numeric_limits<double>::infinity();
  });
  EXPECT_TRUE(o.crashed);
  EXPECT_EQ(o.crash_reason, "non-finite state");
  EXPECT_DOUBLE_EQ(o.crash_time_s, 0.021);
}

TEST(FlightFaults, ARunawayAttitudeEndsTheFlight) {
  Hover h;
  const FlightOutcome o = h.fly([](long k, PlantState<double>& x) {
    if (k == 30) quaternion_WB(x) = quaternion_from_euler_zyx(1.45, 0.0, 0.0);  // 83 deg, beyond 1.4 rad
  });
  EXPECT_TRUE(o.crashed);
  EXPECT_EQ(o.crash_reason, "tilt beyond the limit");
  EXPECT_DOUBLE_EQ(o.crash_time_s, 0.031);
  const FlightOutcome healthy = h.fly([](long, PlantState<double>&) {});
  EXPECT_FALSE(healthy.crashed);
  EXPECT_EQ(healthy.ticks, 200);
}

}  // namespace
}  // namespace quadtune
