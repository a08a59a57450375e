#pragma once
// Closed-loop flights for tests: an airframe, a gain set, a reference and a scenario, flown with
// RK4 in double (or any scalar), returning the record and its metrics.
#include "quadtune/io/airframe_file.hpp"
#include "quadtune/sim/flight_record.hpp"
#include "quadtune/plant/rk4.hpp"
#include "quadtune/sim/starting_gains.hpp"
#include "test_support.hpp"

namespace quadtune::test {

inline Airframe shipped_airframe(const std::string& name) {
  return load_airframe(source_path("problems/airframes/" + name + ".json"));
}

inline Signal sines(double amplitude, double frequency = 1.0, double offset = 0.0) {
  return SinesSignal{offset, {SineTerm{amplitude, frequency, 0.0}}};
}

// The paper's bounded channel disturbance |d_i| <= delta and mass / inertia errors.
inline Scenario paper_scenario(std::uint64_t seed, double delta = 0.5, double error = 0.1) {
  ScenarioSpec spec;
  spec.name = "paper";
  spec.seed = seed;
  spec.mass_error = error;
  spec.inertia_error = error;
  if (delta > 0.0) {
    BoundedChannelDisturbanceSpec d;
    d.bound = Eigen::Vector4d::Constant(delta);
    d.frequency_min_radps = 0.5;
    d.frequency_max_radps = 3.0;
    spec.disturbances.push_back(d);
  }
  return Scenario::realise(spec);
}

struct TestFlight {
  FlightRecord record;
  FlightMetrics metrics;
};

inline TestFlight fly(const Airframe& airframe, const GainSet& gains, const Reference& reference, const Scenario& scenario,
                      double duration_s, int substeps = 1, FlightStart start = FlightStart::at_rest) {
  const PlantModel nominal = PlantModel::from_airframe(airframe);
  const PlantModel plant = scenario.true_plant(nominal);
  ClosedLoopSetup setup{&plant, &scenario, &reference, gains.mode, FlightTiming{gains.control_rate_hz, duration_s}, {},
                        start};
  QuadrotorController<double> controller(gains);
  TestFlight f;
  f.record.mode = gains.mode;
  f.record.outcome = fly_closed_loop<double>(
      setup, controller, initial_state(setup),
      [&](PlantState<double>& x, const PlantInput<double>& u, double, double dt) { rk4_advance(plant, x, u, dt, substeps); },
      [&](const Tick<double>& tick) { f.record.record(tick); });
  f.metrics = compute_metrics(f.record, airframe.weight_N());
  return f;
}

}  // namespace quadtune::test
