// Closed-loop flights of the runtime controllers against the plant.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "test_flights.hpp"

namespace quadtune {
namespace {

using test::fly;
using test::shipped_airframe;
using test::sines;

void print(const char* what, const FlightMetrics& m) {
  std::printf("%s: crashed %d (%s at %.2f) rms z %.4f roll %.4f pitch %.4f yaw %.4f | max %.4f %.4f %.4f %.4f | effort %.3f %.4f %.4f %.4f sat %.2f s\n", what,
              m.crashed, m.crash_reason.c_str(), m.crash_time_s, m.channel[0].rms_error, m.channel[1].rms_error, m.channel[2].rms_error,
              m.channel[3].rms_error, m.channel[0].max_abs_error, m.channel[1].max_abs_error, m.channel[2].max_abs_error,
              m.channel[3].max_abs_error, m.control_effort_rms(0), m.control_effort_rms(1), m.control_effort_rms(2),
              m.control_effort_rms(3), m.saturation_time_s);
}

TEST(ClosedLoop, NntsmcTracksThePapersSineUnderThePapersDisturbance) {
  const Airframe paper = shipped_airframe("paper");
  const GainSet gains = starting_gain_set(paper, ControllerType::nntsmc, FlightMode::attitude, 1000.0);
  const ChannelReference reference({sines(1.0), sines(1.0), sines(1.0), sines(1.0)});
  const auto flight = fly(paper, gains, reference, test::paper_scenario(1), 20.0);
  print("nntsmc paper", flight.metrics);
  EXPECT_FALSE(flight.metrics.crashed);
  for (int c = 0; c < 4; ++c) EXPECT_LT(flight.metrics.channel[static_cast<std::size_t>(c)].rms_error, 0.1);
}

}  // namespace
}  // namespace quadtune

namespace quadtune {
namespace {

TEST(ClosedLoop, EstimatorLearnsTheMassUnderPersistentExcitation) {
  // No disturbance, a sum of three sines in z, no leakage and only the constant neuron: the
  // regressor [x_ddot_f, 1] is persistently exciting, so c_hat must approach the true mass.
  const Airframe paper = test::shipped_airframe("paper");
  GainSet gains = starting_gain_set(paper, ControllerType::nntsmc, FlightMode::attitude, 1000.0);
  gains.structure.rbf_grid_x = 0;
  gains.structure.rbf_grid_v = 0;
  for (auto& k : gains.gains.channel) k(nntsmc_gain::sigma) = 0.0;
  const SinesSignal excitation{0.0, {{0.5, 0.7, 0.0}, {0.3, 1.9, 1.0}, {0.2, 3.1, 2.0}}};
  const ChannelReference reference({excitation, test::sines(0.0), test::sines(0.0), test::sines(0.0)});
  ScenarioSpec spec;
  spec.name = "heavier";
  Scenario scenario = Scenario::realise(spec);
  const PlantModel nominal = PlantModel::from_airframe(paper);
  PlantModel plant = nominal;
  plant.mass_kg = 1.2 * paper.mass_kg;  // 20 % heavier than the controller believes
  ClosedLoopSetup setup{&plant, &scenario, &reference, FlightMode::attitude, FlightTiming{1000.0, 60.0}, {}};
  QuadrotorController<double> controller(gains);
  double c_hat = 0.0;
  fly_closed_loop<double>(
      setup, controller, initial_state(setup),
      [&](PlantState<double>& x, const PlantInput<double>& u, double, double dt) { rk4_advance(plant, x, u, dt, 1); },
      [&](const Tick<double>& tick) { c_hat = tick.telemetry.channel[0].c_hat; });
  std::printf("c_hat z after 60 s: %.4f (true mass %.4f, nominal %.4f)\n", c_hat, plant.mass_kg, paper.mass_kg);
  EXPECT_NEAR(c_hat, plant.mass_kg, 0.1 * plant.mass_kg);
}

}  // namespace
}  // namespace quadtune

namespace quadtune {
namespace {

TEST(ClosedLoop, EstimatesStayBoundedUnderThePapersDisturbance) {
  // Theorem 1 promises a residual set, not convergence: under the paper's disturbance the
  // estimates must stay finite and inside their projections while tracking holds.
  const Airframe paper = test::shipped_airframe("paper");
  const GainSet gains = starting_gain_set(paper, ControllerType::nntsmc, FlightMode::attitude, 1000.0);
  const ChannelReference reference({test::sines(1.0), test::sines(1.0), test::sines(1.0), test::sines(1.0)});
  const auto flight = test::fly(paper, gains, reference, test::paper_scenario(3), 60.0);
  ASSERT_FALSE(flight.metrics.crashed);
  const auto names = inner_channel_names();
  for (std::size_t c = 0; c < 4; ++c) {
    double c_lo = 1e300, c_hi = -1e300, w_hi = 0.0, L_lo = 1e300, L_hi = -1e300;
    for (const auto& t : flight.record.channel) {
      ASSERT_TRUE(std::isfinite(t[c].c_hat) && std::isfinite(t[c].w_norm) && std::isfinite(t[c].L_hat));
      c_lo = std::min(c_lo, t[c].c_hat);
      c_hi = std::max(c_hi, t[c].c_hat);
      w_hi = std::max(w_hi, t[c].w_norm);
      L_lo = std::min(L_lo, t[c].L_hat);
      L_hi = std::max(L_hi, t[c].L_hat);
    }
    const ChannelGains<double>& g = gains.gains.channel[c];
    std::printf("%s: c_hat in [%.4g, %.4g] (nominal %.4g, projection [%.4g, %.4g]), max ||w_hat|| %.4g (bound %.4g), "
                "L_hat in [%.4g, %.4g]; RMS error %.4f\n",
                names[c].c_str(), c_lo, c_hi, gains.nominal.nominal_c()(static_cast<int>(c)), g(nntsmc_gain::c_min),
                g(nntsmc_gain::c_max), w_hi, g(nntsmc_gain::w_max), L_lo, L_hi, flight.metrics.channel[c].rms_error);
    EXPECT_GE(c_lo, g(nntsmc_gain::c_min));
    EXPECT_LE(c_hi, g(nntsmc_gain::c_max));
    EXPECT_LE(w_hi, g(nntsmc_gain::w_max) * (1.0 + 1e-12));
    EXPECT_GE(L_lo, g(nntsmc_gain::L_min));
    EXPECT_LE(L_hi, g(nntsmc_gain::L_max));
    EXPECT_LT(flight.metrics.channel[c].rms_error, 0.1);
  }
}

}  // namespace
}  // namespace quadtune
