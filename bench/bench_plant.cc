// Plant and integrator speed on the shipped x500 airframe:
//   Rk4Step          one RK4 step of the 17-state plant (4 right-hand sides)
//   Rk4StepAero/0,1  the same step in forward flight with wind, rotor and frame aerodynamics off (0)
//                    or on (1: every term of docs/plant.md §2.1 nonzero)
//   CvodeTick        one 1 ms control tick with CVODE at its default tolerances (re-init included)
//   Flight10s/rk4    a 10 s open-loop flight at 1 kHz, RK4 with 1 substep (goal: under 5 ms)
//   Flight10s/cvode  the same flight with CVODE
#include <benchmark/benchmark.h>

#include "quadtune/io/airframe_file.hpp"
#include "quadtune/io/csv.hpp"
#include "quadtune/plant/cvode_integrator.hpp"
#include "quadtune/sim/open_loop.hpp"
#include "quadtune/plant/rk4.hpp"

namespace quadtune {
namespace {

const Airframe& x500() {
  static const Airframe a = load_airframe(QUADTUNE_SOURCE_DIR "/problems/airframes/x500.json");
  return a;
}

PlantState<double> hovering(const Airframe& a) {
  return state_at_rest<double>(Eigen::Vector3d::Zero(), Eigen::Vector4d::Constant(a.hover_rotor_speed_radps()));
}

void Rk4Step(benchmark::State& state) {
  const PlantModel model = PlantModel::from_airframe(x500());
  PlantState<double> x = hovering(x500());
  PlantInput<double> u;
  u.rotor_speed_cmd_radps = Eigen::Vector4d(760.0, 755.0, 758.0, 757.0);
  for (auto _ : state) {
    rk4_step(model, x, u, 1e-3);
    benchmark::DoNotOptimize(x.data());
  }
  state.counters["steps_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(Rk4Step);

void Rk4StepAero(benchmark::State& state) {
  Airframe a = x500();
  if (state.range(0) == 1) {
    a.aerodynamics.rotor_drag_kg_per_rad = 8.06428e-5;
    a.aerodynamics.induced_inflow_kg_per_rad = 2.32e-4;
    a.aerodynamics.translational_lift_kg_per_m = 3.39e-3;
    a.aerodynamics.flapping_kgm_per_rad = 1e-6;
    a.aerodynamics.parasitic_drag_kg_per_m = Eigen::Vector3d(0.005, 0.005, 0.01);
    a.aerodynamics.rotor_hub_height_m = 0.02;
  }
  const PlantModel model = PlantModel::from_airframe(a);
  PlantState<double> x = hovering(a);
  velocity_W(x) = Eigen::Vector3d(2.0, -1.0, 0.3);
  rates_B(x) = Eigen::Vector3d(0.2, -0.1, 0.05);
  PlantInput<double> u;
  u.rotor_speed_cmd_radps = Eigen::Vector4d(760.0, 755.0, 758.0, 757.0);
  u.wind_W_mps = Eigen::Vector3d(1.0, 0.5, 0.0);
  const PlantState<double> x0 = x;
  long k = 0;
  for (auto _ : state) {
    if ((++k & 1023) == 0) x = x0;  // stay near the flight condition
    rk4_step(model, x, u, 1e-3);
    benchmark::DoNotOptimize(x.data());
  }
  state.SetLabel(state.range(0) == 1 ? "aerodynamics on" : "aerodynamics off");
}
BENCHMARK(Rk4StepAero)->Arg(0)->Arg(1);

void CvodeTick(benchmark::State& state) {
  const PlantModel model = PlantModel::from_airframe(x500());
  IntegratorOptions options;
  options.method = IntegratorMethod::cvode;
  CvodeIntegrator cvode(model, options);
  PlantState<double> x = hovering(x500());
  PlantInput<double> u;
  double t = 0.0;
  long k = 0;
  for (auto _ : state) {
    u.rotor_speed_cmd_radps = Eigen::Vector4d::Constant(757.5) + Eigen::Vector4d(5.0, -5.0, 5.0, -5.0) * ((k++ % 20) < 10 ? 1.0 : -1.0);
    cvode.advance(x, u, t, 1e-3);
    t += 1e-3;
    benchmark::DoNotOptimize(x.data());
  }
  state.counters["ticks_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["steps_per_tick"] = static_cast<double>(cvode.stats().steps) / static_cast<double>(state.iterations());
  state.counters["rhs_per_tick"] = static_cast<double>(cvode.stats().rhs_evaluations) / static_cast<double>(state.iterations());
}
BENCHMARK(CvodeTick);

void Flight10s(benchmark::State& state) {
  const PlantModel model = PlantModel::from_airframe(x500());
  const RotorCommandSchedule commands = load_rotor_commands_csv(QUADTUNE_SOURCE_DIR "/problems/replays/x500_manoeuvre.csv");
  IntegratorOptions options;
  options.method = state.range(0) == 0 ? IntegratorMethod::rk4 : IntegratorMethod::cvode;
  const FlightTiming timing{1000.0, 10.0};
  for (auto _ : state) {
    auto integrator = make_integrator(model, options);
    const OpenLoopTrace trace = fly_open_loop(hovering(x500()), commands, timing, *integrator);
    benchmark::DoNotOptimize(trace.state.back().data());
  }
  state.SetLabel(to_string(options.method));
}
BENCHMARK(Flight10s)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace quadtune
