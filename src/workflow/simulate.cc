#include "quadtune/workflow/simulate.hpp"

#include <chrono>
#include <filesystem>

#include "quadtune/core/strict_json.hpp"
#include "quadtune/io/disturbance_set.hpp"
#include "quadtune/io/flight_files.hpp"
#include "quadtune/io/output_files.hpp"
#include "quadtune/io/scenario_json.hpp"
#include "quadtune/sim/monte_carlo.hpp"
#include "quadtune/workflow/interruption.hpp"

namespace quadtune {
namespace {

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

nlohmann::json state_json(const PlantState<double>& x) {
  const Eigen::Vector3d euler = euler_zyx<double>(rotation_WB<double>(quaternion_WB(x)));
  auto vec = [](auto v) {
    nlohmann::json a = nlohmann::json::array();
    for (int i = 0; i < v.size(); ++i) a.push_back(v(i));
    return a;
  };
  return {{"position_W_m", vec(position_W(x))},  {"velocity_W_mps", vec(velocity_W(x))},
          {"quaternion_WB", vec(quaternion_WB(x))}, {"euler_zyx_rad", vec(euler)},
          {"rates_B_radps", vec(rates_B(x))},    {"rotor_speeds_radps", vec(rotor_speeds(x))}};
}

nlohmann::ordered_json integrator_json(const IntegratorOptions& o, const IntegratorStats& s) {
  return {{"method", to_string(o.method)},     {"rk4_substeps", o.rk4_substeps}, {"cvode_rtol", o.cvode_rtol},
          {"cvode_atol", o.cvode_atol},        {"steps", s.steps},               {"rhs_evaluations", s.rhs_evaluations}};
}

// Runs `fly` (which writes into `out`) with `out` created first; when `out` was made for it and
// `fly` throws, the directory goes again (only if empty: nothing left behind).
template <typename Fly>
void in_output_directory(const std::string& out, Fly fly) {
  const bool out_existed = std::filesystem::exists(out);
  ensure_directory(out);
  try {
    fly();
  } catch (...) {
    std::error_code ignored;
    if (!out_existed) std::filesystem::remove(out, ignored);
    throw;
  }
}

}  // namespace

ChosenScenario choose_scenario(const Problem& problem, const ScenarioChoice& c) {
  if (!c.set_file.empty() && (c.seed >= 0 || c.nominal || c.validation_sample >= 0))
    throw InputError("--set: flies scenario --scenario K of a disturbance set; do not give --seed, --nominal or "
                     "--validation-sample with it");
  if (c.validation_sample >= 0 && (c.seed >= 0 || c.nominal))
    throw InputError("--validation-sample: flies sample K of the problem's validation section; do not give --seed or "
                     "--nominal with it");
  if (c.set_file.empty() != (c.set_scenario < 0))
    throw InputError("--set FILE and --scenario K go together: give both or neither");
  ScenarioSpec spec = problem.scenario;
  if (c.seed >= 0) spec.seed = static_cast<std::uint64_t>(c.seed);
  ChosenScenario chosen{c.nominal ? Scenario::nominal() : Scenario::realise(spec), nlohmann::json()};
  if (!c.set_file.empty()) {
    const DisturbanceSet set = load_disturbance_set(c.set_file);
    if (c.set_scenario >= set.size())
      throw InputError("--scenario: value " + std::to_string(c.set_scenario) + " is out of range: " + c.set_file +
                       " holds scenarios 0.." + std::to_string(set.size() - 1));
    DrawnScenario drawn = set.draw(static_cast<int>(c.set_scenario));
    chosen = {std::move(drawn.scenario), std::move(drawn.record)};
  }
  if (c.validation_sample >= 0) {
    if (!problem.validation) throw InputError(problem.file + ": /validation: the problem has no validation section");
    const ValidationSamples samples(problem.name, problem.validation->scenario, problem.validation->count);
    if (c.validation_sample >= samples.size())
      throw InputError("--validation-sample: value " + std::to_string(c.validation_sample) + " is out of range: " +
                       problem.file + " validates samples 0.." + std::to_string(samples.size() - 1));
    DrawnScenario drawn = samples.draw(static_cast<int>(c.validation_sample));
    chosen = {std::move(drawn.scenario), std::move(drawn.record)};
  }
  return chosen;
}

TracedFlight fly_traced(const Problem& problem, const GainSet& gains, const Scenario& scenario, const std::string& out,
                        NumberFormat trace_format, const std::atomic<int>* interrupt) {
  TracedFlight traced;
  in_output_directory(out, [&] {
    const auto start = std::chrono::steady_clock::now();
    FlightTraceStream trace(out + "/trace.csv", gains.mode, gains.type, trace_format);
    traced.flight = simulate_flight_streamed(problem, gains, scenario, [&](const Tick<double>& tick) {
      throw_if_interrupted(interrupt);
      trace.write(tick);
    });
    trace.commit();
    traced.wall_s = seconds_since(start);
  });
  return traced;
}

nlohmann::ordered_json flight_report(const Problem& problem, const std::string& gain_set_file, const GainSet& gains,
                                     const ChosenScenario& chosen, bool from_set, const TracedFlight& traced) {
  nlohmann::ordered_json report;
  report["problem"] = problem.name;
  report["problem_file"] = problem.file;
  report["problem_sha256"] = problem.sha256;
  report["gain_set_file"] = gain_set_file;
  report["controller"] = to_string(gains.type);
  report["mode"] = to_string(gains.mode);
  report["control_rate_hz"] = problem.timing.control_rate_hz;
  if (!chosen.record.is_null())
    report[from_set ? "disturbance_set" : "validation_sample"] = nlohmann::ordered_json::parse(chosen.record.dump());
  report["scenario"] = nlohmann::ordered_json::parse(scenario_to_json(chosen.scenario).dump());
  report["integrator"] = integrator_json(problem.integrator, traced.flight.integrator);
  report["metrics"] = metrics_to_json(traced.flight.metrics);
  return report;
}

ReplayedFlight fly_replay_traced(const Airframe& airframe, const RotorCommandSchedule& commands,
                                 const FlightTiming& timing, const IntegratorOptions& integrator_options,
                                 const PlantState<double>& x0, const std::string& out, NumberFormat trace_format,
                                 const std::atomic<int>* interrupt) {
  const PlantModel model = PlantModel::from_airframe(airframe);
  auto integrator = make_integrator(model, integrator_options);
  ReplayedFlight replayed;
  in_output_directory(out, [&] {
    // The trace is streamed as the flight goes (docs/formats.md §10.3): nothing of it is kept.
    CsvWriter trace(out + "/trace.csv", trace_format);
    trace.header(open_loop_trace_columns());
    std::vector<double> row;
    const auto start = std::chrono::steady_clock::now();
    replayed.final_state = fly_open_loop(x0, commands, timing, *integrator,
                                         [&](double t, const PlantState<double>& x, const Eigen::Vector4d& cmd) {
                                           throw_if_interrupted(interrupt);
                                           open_loop_trace_row(t, x, cmd, row);
                                           trace.row(row);
                                         });
    replayed.wall_s = seconds_since(start);
    trace.commit();
  });
  replayed.integrator = integrator->stats();
  return replayed;
}

nlohmann::ordered_json replay_summary(const Airframe& airframe, const std::string& airframe_file,
                                      const std::string& rotor_commands_file, const FlightTiming& timing,
                                      const IntegratorOptions& integrator, const ReplayedFlight& replayed) {
  nlohmann::ordered_json summary;
  summary["airframe"] = airframe.name;
  summary["airframe_file"] = airframe_file;
  summary["rotor_commands_file"] = rotor_commands_file;
  summary["control_rate_hz"] = timing.control_rate_hz;
  summary["duration_s"] = timing.duration_s;
  summary["ticks"] = timing.ticks();
  summary["integrator"] = integrator_json(integrator, replayed.integrator);
  summary["final_state"] = nlohmann::ordered_json::parse(state_json(replayed.final_state).dump());
  return summary;
}

}  // namespace quadtune
