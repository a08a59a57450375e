// quadtune simulate: one flight, written as a trace (CSV), metrics or a summary (JSON) and figures.
//   closed loop:  --problem FILE [--gains FILE] [--seed N | --nominal | --set FILE --scenario K |
//                 --validation-sample K]
//   open loop:    --airframe FILE --rotor-commands FILE  (replay of commanded rotor speeds)
#include <chrono>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "cli/flight_inputs.hpp"
#include "quadtune/io/airframe_file.hpp"
#include "quadtune/io/disturbance_set.hpp"
#include "quadtune/io/csv.hpp"
#include "quadtune/io/flight_files.hpp"
#include "quadtune/io/scenario_json.hpp"
#include "quadtune/runtime/gain_set_file.hpp"
#include "quadtune/io/output_files.hpp"
#include "quadtune/io/problem_file.hpp"
#include "quadtune/core/rules.hpp"
#include "quadtune/core/strict_json.hpp"
#include "quadtune/report/figures.hpp"
#include "quadtune/sim/open_loop.hpp"
#include "quadtune/sim/simulation.hpp"

namespace quadtune::cli {
namespace {

struct SimulateOptions {
  std::string problem_file;
  std::string gains_file;
  long seed = -1;
  bool nominal = false;
  std::string set_file;
  long set_scenario = -1;
  long validation_sample = -1;
  std::string airframe_file;
  std::string rotor_commands_file;
  std::string out_dir;
  double control_rate_hz = 1000.0;
  double duration_s = 0.0;
  std::string integrator = "rk4";
  int substeps = 1;
  double rtol = IntegratorOptions{}.cvode_rtol;
  double atol = IntegratorOptions{}.cvode_atol;
  std::vector<double> initial_position_m{0.0, 0.0, 0.0};
  bool figures = true;
  bool quiet = false;
  // Which options the user gave (they override the problem's values).
  bool has_rate = false, has_duration = false, has_integrator = false, has_substeps = false, has_rtol = false,
       has_atol = false;
};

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

// The options that override a field of FlightTiming or IntegratorOptions, whose validate() rules
// the command line shares with the problem file.
std::string option_for(const std::string& field) {
  if (field == "control_rate_hz") return "--rate";
  if (field == "duration_s") return "--duration";
  if (field == "rk4_substeps") return "--substeps";
  if (field == "cvode_rtol") return "--rtol";
  if (field == "cvode_atol") return "--atol";
  return field;
}

void enforce_options(const FlightTiming& timing, const IntegratorOptions& integrator) {
  for (const RuleCheck& broken : {timing.validate(), integrator.validate()})
    if (broken) throw InputError(option_for(broken->field) + ": " + broken->message);
}

void apply_integrator_overrides(const SimulateOptions& o, IntegratorOptions& integrator) {
  if (o.has_integrator) integrator.method = o.integrator == "cvode" ? IntegratorMethod::cvode : IntegratorMethod::rk4;
  if (o.has_substeps) integrator.rk4_substeps = o.substeps;
  if (o.has_rtol) integrator.cvode_rtol = o.rtol;
  if (o.has_atol) integrator.cvode_atol = o.atol;
}

nlohmann::ordered_json integrator_json(const IntegratorOptions& o, const IntegratorStats& s) {
  return {{"method", to_string(o.method)},     {"rk4_substeps", o.rk4_substeps}, {"cvode_rtol", o.cvode_rtol},
          {"cvode_atol", o.cvode_atol},        {"steps", s.steps},               {"rhs_evaluations", s.rhs_evaluations}};
}

int run_closed_loop(const SimulateOptions& o) {
  Problem problem = load_problem(o.problem_file);
  const GainSet gains = gains_to_fly(problem, o.gains_file, false);
  if (o.has_rate && o.control_rate_hz != gains.control_rate_hz)
    throw InputError("--rate: the gain set was made for " + describe_value(gains.control_rate_hz) +
                     " Hz; a controller flies at the rate it was tuned for");
  problem.timing.control_rate_hz = gains.control_rate_hz;
  if (o.has_duration) problem.timing.duration_s = o.duration_s;
  apply_integrator_overrides(o, problem.integrator);
  enforce_options(problem.timing, problem.integrator);
  if (!o.set_file.empty() && (o.seed >= 0 || o.nominal || o.validation_sample >= 0))
    throw InputError("--set: flies scenario --scenario K of a disturbance set; do not give --seed, --nominal or "
                     "--validation-sample with it");
  if (o.validation_sample >= 0 && (o.seed >= 0 || o.nominal))
    throw InputError("--validation-sample: flies sample K of the problem's validation section; do not give --seed or "
                     "--nominal with it");
  if (o.set_file.empty() != (o.set_scenario < 0))
    throw InputError("--set FILE and --scenario K go together: give both or neither");
  ScenarioSpec spec = problem.scenario;
  if (o.seed >= 0) spec.seed = static_cast<std::uint64_t>(o.seed);
  Scenario scenario = o.nominal ? Scenario::nominal() : Scenario::realise(spec);
  nlohmann::json set_record;
  if (!o.set_file.empty()) {
    const DisturbanceSet set = load_disturbance_set(o.set_file);
    if (o.set_scenario >= set.size())
      throw InputError("--scenario: value " + std::to_string(o.set_scenario) + " is out of range: " + o.set_file +
                       " holds scenarios 0.." + std::to_string(set.size() - 1));
    DrawnScenario drawn = set.draw(static_cast<int>(o.set_scenario));
    scenario = std::move(drawn.scenario);
    set_record = std::move(drawn.record);
  }
  if (o.validation_sample >= 0) {
    if (!problem.validation) throw InputError(problem.file + ": /validation: the problem has no validation section");
    const ValidationSamples samples(problem.name, problem.validation->scenario, problem.validation->count);
    if (o.validation_sample >= samples.size())
      throw InputError("--validation-sample: value " + std::to_string(o.validation_sample) + " is out of range: " +
                       problem.file + " validates samples 0.." + std::to_string(samples.size() - 1));
    DrawnScenario drawn = samples.draw(static_cast<int>(o.validation_sample));
    scenario = std::move(drawn.scenario);
    set_record = std::move(drawn.record);
  }

  const auto start = std::chrono::steady_clock::now();
  const SimulationResult result = simulate_flight(problem, gains, scenario);
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  nlohmann::ordered_json report;
  report["problem"] = problem.name;
  report["problem_file"] = problem.file;
  report["problem_sha256"] = problem.sha256;
  report["gain_set_file"] = o.gains_file.empty() ? problem.gain_set_file : o.gains_file;
  report["controller"] = to_string(gains.type);
  report["mode"] = to_string(gains.mode);
  report["control_rate_hz"] = problem.timing.control_rate_hz;
  if (!set_record.is_null())
    report[o.set_file.empty() ? "validation_sample" : "disturbance_set"] = nlohmann::ordered_json::parse(set_record.dump());
  report["scenario"] = nlohmann::ordered_json::parse(scenario_to_json(scenario).dump());
  report["integrator"] = integrator_json(problem.integrator, result.integrator);
  report["metrics"] = metrics_to_json(result.metrics);

  const std::string out = o.out_dir.empty() ? "results/" + problem.name + "/simulate" : o.out_dir;
  ensure_directory(out);
  write_file_atomically(out + "/trace.csv", flight_trace_csv(result.record, gains.type));
  write_file_atomically(out + "/metrics.json", report.dump(2) + "\n");
  std::vector<std::string> written = {"trace.csv", "metrics.json"};
  if (o.figures) {
    const FigureSet figures =
        write_flight_figures(out + "/trace.csv", out, problem.name + ", " + to_string(gains.type) + ", " + scenario.name());
    written.push_back(std::to_string(figures.files.size()) + " figures");
  }
  if (!o.quiet) {
    std::cerr << "quadtune simulate: " << problem.name << " with " << to_string(gains.type) << " under " << scenario.name()
              << ": " << (result.metrics.crashed ? "CRASHED (" + result.metrics.crash_reason + ")" : "flown") << " in "
              << wall_s * 1e3 << " ms; position RMS error " << result.metrics.position_rms_error_m << " m; wrote";
    for (const auto& w : written) std::cerr << " " << w;
    std::cerr << " to " << out << "\n";
  }
  return 0;
}

int run_replay(const SimulateOptions& o) {
  if (o.airframe_file.empty() || o.rotor_commands_file.empty())
    throw InputError("--problem FILE flies a closed loop; --airframe FILE --rotor-commands FILE replays commands: give one");
  const Airframe airframe = load_airframe(o.airframe_file);
  const RotorCommandSchedule commands = load_rotor_commands_csv(o.rotor_commands_file);
  FlightTiming timing;
  timing.control_rate_hz = o.control_rate_hz;
  timing.duration_s = o.has_duration ? o.duration_s : commands.end_time_s();
  IntegratorOptions integrator_options;
  integrator_options.method = o.integrator == "cvode" ? IntegratorMethod::cvode : IntegratorMethod::rk4;
  integrator_options.rk4_substeps = o.substeps;
  integrator_options.cvode_rtol = o.rtol;
  integrator_options.cvode_atol = o.atol;
  enforce_options(timing, integrator_options);
  if (timing.ticks() < 1)
    throw InputError("--duration: the flight must last at least one control period (" +
                     std::to_string(timing.period_s()) + " s)");

  const PlantModel model = PlantModel::from_airframe(airframe);
  const Eigen::Vector3d p0(o.initial_position_m[0], o.initial_position_m[1], o.initial_position_m[2]);
  const PlantState<double> x0 = state_at_rest<double>(p0, clipped_rotor_command<double>(model, commands.at(0.0)));
  auto integrator = make_integrator(model, integrator_options);

  const auto start = std::chrono::steady_clock::now();
  const OpenLoopTrace trace = fly_open_loop(x0, commands, timing, *integrator);
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  nlohmann::ordered_json summary;
  summary["airframe"] = airframe.name;
  summary["airframe_file"] = o.airframe_file;
  summary["rotor_commands_file"] = o.rotor_commands_file;
  summary["control_rate_hz"] = timing.control_rate_hz;
  summary["duration_s"] = timing.duration_s;
  summary["ticks"] = timing.ticks();
  summary["integrator"] = integrator_json(integrator_options, integrator->stats());
  summary["final_state"] = nlohmann::ordered_json::parse(state_json(trace.state.back()).dump());

  const std::string out = o.out_dir.empty() ? "results/simulate" : o.out_dir;
  ensure_directory(out);
  write_file_atomically(out + "/trace.csv", open_loop_trace_csv(trace));
  write_file_atomically(out + "/flight.json", summary.dump(2) + "\n");
  if (!o.quiet)
    std::cerr << "quadtune simulate: replayed " << timing.ticks() << " ticks of " << airframe.name << " with "
              << to_string(integrator_options.method) << " in " << wall_s * 1e3 << " ms; wrote " << out
              << "/trace.csv and flight.json\n";
  return 0;
}

}  // namespace

void add_simulate_command(CLI::App& app, Action& run) {
  auto o = std::make_shared<SimulateOptions>();
  CLI::App* cmd = app.add_subcommand(
      "simulate", "Fly a problem in closed loop (trace CSV, metrics JSON, figures), or replay rotor commands open loop");
  cmd->add_option("--problem", o->problem_file, "Problem file (problems/*.json): closed-loop flight");
  cmd->add_option("--gains", o->gains_file, "Gain set to fly instead of the problem's starting gain set");
  cmd->add_option("--seed", o->seed, "Scenario seed instead of the problem's")->check(CLI::Range(0L, 1L << 53));
  cmd->add_flag("--nominal", o->nominal, "Fly the nominal plant: no parameter errors, no disturbances");
  cmd->add_option("--set", o->set_file, "Disturbance set (problems/disturbances/*.json) to draw the scenario from");
  cmd->add_option("--scenario", o->set_scenario, "Index k of the set's scenario to fly, from 0")
      ->check(CLI::Range(0L, 1000000L));
  cmd->add_option("--validation-sample", o->validation_sample,
                  "Fly sample K of the problem's validation section (as quadtune validate flew it), from 0")
      ->check(CLI::Range(0L, 1000000L));
  cmd->add_option("--airframe", o->airframe_file, "Open-loop replay: airframe file (problems/airframes/*.json)");
  cmd->add_option("--rotor-commands", o->rotor_commands_file,
                  "Open-loop replay: CSV time_s,omega1_radps..omega4_radps, each row held until the next");
  cmd->add_option("--out", o->out_dir, "Output directory (default results/<problem>/simulate, or results/simulate)");
  // The numeric options obey the problem file's rules (FlightTiming and IntegratorOptions::validate).
  auto* rate = cmd->add_option("--rate", o->control_rate_hz, "Replay: control (zero-order-hold) rate in Hz, [10, 1e5] [1000]");
  auto* duration = cmd->add_option("--duration", o->duration_s,
                                   "Flight duration in s, (0, 3600] (default: the problem's, or the last command row's time)");
  auto* integrator = cmd->add_option("--integrator", o->integrator, "rk4 (fixed step) or cvode (adaptive)")
                         ->check(CLI::IsMember({"rk4", "cvode"}));
  auto* substeps = cmd->add_option("--substeps", o->substeps, "RK4 steps per control period, [1, 1000]");
  auto* rtol = cmd->add_option("--rtol", o->rtol, "CVODE relative tolerance, [1e-14, 1e-2]");
  auto* atol = cmd->add_option("--atol", o->atol, "CVODE absolute tolerance, [1e-16, 1]");
  cmd->add_option("--position", o->initial_position_m, "Replay: initial position x y z in m (world, z up)")->expected(3);
  cmd->add_flag("!--no-figures", o->figures, "Do not draw the figures");
  cmd->add_flag("--quiet", o->quiet, "Print nothing on success");
  cmd->callback([&run, o, rate, duration, integrator, substeps, rtol, atol] {
    o->has_rate = rate->count() > 0;
    o->has_duration = duration->count() > 0;
    o->has_integrator = integrator->count() > 0;
    o->has_substeps = substeps->count() > 0;
    o->has_rtol = rtol->count() > 0;
    o->has_atol = atol->count() > 0;
    run = [o] { return o->problem_file.empty() ? run_replay(*o) : run_closed_loop(*o); };
  });
}

}  // namespace quadtune::cli
