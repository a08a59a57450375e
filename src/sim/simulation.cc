#include "quadtune/sim/simulation.hpp"

namespace quadtune {

namespace {

// Flies the closed loop, handing every tick to observe(tick); returns the outcome.
template <typename Observer>
FlightOutcome fly(const Problem& problem, const GainSet& gains, const Scenario& scenario, Observer&& observe,
                  IntegratorStats* stats) {
  const PlantModel plant = scenario.true_plant(PlantModel::from_airframe(problem.airframe));
  ClosedLoopSetup setup{&plant, &scenario, problem.reference.get(), gains.mode, problem.timing, problem.limits,
                        problem.start};
  auto integrator = make_integrator(plant, problem.integrator);
  QuadrotorController<double> controller(gains);
  const FlightOutcome outcome = fly_closed_loop<double>(
      setup, controller, initial_state(setup),
      [&](PlantState<double>& x, const PlantInput<double>& u, double t, double dt, const PlantModel& tick_plant) {
        integrator->set_motor_efficiency(tick_plant.motor_efficiency);
        integrator->advance(x, u, t, dt);
      },
      observe);
  if (stats) *stats = integrator->stats();
  return outcome;
}

}  // namespace

SimulationResult simulate_flight(const Problem& problem, const GainSet& gains, const Scenario& scenario) {
  SimulationResult result;
  result.record.mode = gains.mode;
  result.record.outcome = fly(
      problem, gains, scenario, [&](const Tick<double>& tick) { result.record.record(tick); }, &result.integrator);
  result.metrics = compute_metrics(result.record, gains.nominal.weight_N());
  return result;
}

FlightMetrics simulate_flight_metrics(const Problem& problem, const GainSet& gains, const Scenario& scenario) {
  MetricSeries series(gains.mode, problem.timing.ticks(), gains.nominal.weight_N());
  series.outcome = fly(problem, gains, scenario, [&](const Tick<double>& tick) { series.record(tick); }, nullptr);
  return compute_metrics(series);
}

StreamedFlight simulate_flight_streamed(const Problem& problem, const GainSet& gains, const Scenario& scenario,
                                        const std::function<void(const Tick<double>&)>& observe) {
  StreamedFlight result;
  MetricSeries series(gains.mode, problem.timing.ticks(), gains.nominal.weight_N());
  series.outcome = fly(
      problem, gains, scenario,
      [&](const Tick<double>& tick) {
        series.record(tick);
        observe(tick);
      },
      &result.integrator);
  result.metrics = compute_metrics(series);
  return result;
}

}  // namespace quadtune
