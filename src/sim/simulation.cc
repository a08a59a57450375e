#include "quadtune/sim/simulation.hpp"

namespace quadtune {

SimulationResult simulate_flight(const Problem& problem, const GainSet& gains, const Scenario& scenario) {
  const PlantModel plant = scenario.true_plant(PlantModel::from_airframe(problem.airframe));
  ClosedLoopSetup setup{&plant, &scenario, problem.reference.get(), gains.mode, problem.timing, problem.limits};
  auto integrator = make_integrator(plant, problem.integrator);
  QuadrotorController<double> controller(gains);
  SimulationResult result;
  result.record.mode = gains.mode;
  result.record.outcome = fly_closed_loop<double>(
      setup, controller, initial_state(setup),
      [&](PlantState<double>& x, const PlantInput<double>& u, double t, double dt, const PlantModel& tick_plant) {
        integrator->set_motor_efficiency(tick_plant.motor_efficiency);
        integrator->advance(x, u, t, dt);
      },
      [&](const Tick<double>& tick) { result.record.record(tick); });
  result.metrics = compute_metrics(result.record, gains.nominal.weight_N());
  result.integrator = integrator->stats();
  return result;
}

}  // namespace quadtune
