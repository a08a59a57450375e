// quadtune simulate: one flight, written as a trace (CSV), metrics or a summary (JSON) and figures.
//   closed loop:  --problem FILE [--gains FILE] [--seed N | --nominal | --set FILE --scenario K |
//                 --validation-sample K]
//   open loop:    --airframe FILE --rotor-commands FILE [--position --velocity --attitude --body-rates
//                 --rotor-speeds]  (replay of commanded rotor speeds, docs/formats.md §10.2)
// An option the chosen flight does not use is refused, never ignored. The flights and what they
// write are quadtune/workflow/simulate.hpp's; the command checks the options, calls it and prints.
#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "cli/interrupt.hpp"
#include "cli/warnings.hpp"
#include "quadtune/io/airframe_file.hpp"
#include "quadtune/io/csv.hpp"
#include "quadtune/runtime/gain_set_file.hpp"
#include "quadtune/io/output_files.hpp"
#include "quadtune/io/problem_file.hpp"
#include "quadtune/core/rules.hpp"
#include "quadtune/core/strict_json.hpp"
#include "quadtune/report/figures.hpp"
#include "quadtune/sim/open_loop.hpp"
#include "quadtune/sim/simulation.hpp"
#include "quadtune/workflow/simulate.hpp"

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
  std::vector<double> initial_velocity_mps, initial_attitude_rad, initial_rates_radps, initial_rotor_speeds_radps;
  std::string trace_precision = "10";
  bool figures = true;
  bool quiet = false;
  // Which options the user gave (they override the problem's values).
  bool has_rate = false, has_duration = false, has_integrator = false, has_substeps = false, has_rtol = false,
       has_atol = false;
  std::vector<std::string> replay_options_given;  // --airframe, --position, ... as given
};

// The ranges of the replay's initial-state options (docs/commands.md §3).
const Range kInitialPositionRange = Range::closed(-1e4, 1e4);  // m, as a reference's coordinates
const Range kInitialVelocityRange = Range::closed(-100.0, 100.0);  // m/s
const Range kRollYawRange = Range::closed(-M_PI, M_PI);            // rad
const Range kPitchRange = Range::closed(-M_PI / 2, M_PI / 2);      // rad
const Range kInitialRateRange = Range::closed(-100.0, 100.0);      // rad/s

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
  // An option of the other integrator would be ignored: refused (docs/commands.md §3).
  const bool rk4 = integrator.method == IntegratorMethod::rk4;
  const char* method = rk4 ? "rk4" : "cvode";
  if (rk4 && (o.has_rtol || o.has_atol))
    throw InputError(std::string(o.has_rtol ? "--rtol" : "--atol") + ": a CVODE tolerance, but the flight integrates with " +
                     method + ": give --integrator cvode with it, or leave it out");
  if (!rk4 && o.has_substeps)
    throw InputError(std::string("--substeps: RK4 steps per control period, but the flight integrates with ") + method +
                     ": give --integrator rk4 with it, or leave it out");
}

// A warning when the RK4 step h = 1 / (rate * substeps) exceeds the smallest motor time constant
// tau_m > 0: the motor lag is then integrated with a step longer than itself (docs/commands.md
// §3). Printed on stderr, even with --quiet.
void warn_rk4_step(const IntegratorOptions& integrator, double rate_hz, double tau_m_s, const std::string& airframe) {
  if (integrator.method != IntegratorMethod::rk4 || !(tau_m_s > 0.0)) return;
  const double h = 1.0 / (rate_hz * integrator.rk4_substeps);
  if (h <= tau_m_s) return;
  const long needed = static_cast<long>(std::ceil(1.0 / (rate_hz * tau_m_s)));
  std::cerr << "quadtune: warning: the RK4 step 1/(rate * substeps) = " << format_number(h)
            << " s exceeds the motor time constant tau_m = " << format_number(tau_m_s) << " s of " << airframe
            << ": give --substeps " << needed << " or more, or --integrator cvode\n";
}

// The problem as flown: the gain set's control rate, the duration and integrator options given.
void apply_flight_overrides(const SimulateOptions& o, Problem& problem, const GainSet& gains) {
  if (o.has_rate && o.control_rate_hz != gains.control_rate_hz)
    throw InputError("--rate: the gain set was made for " + describe_value(gains.control_rate_hz) +
                     " Hz; a controller flies at the rate it was tuned for");
  problem.timing.control_rate_hz = gains.control_rate_hz;
  if (o.has_duration) problem.timing.duration_s = o.duration_s;
  apply_integrator_overrides(o, problem.integrator);
  enforce_options(problem.timing, problem.integrator);
  warn_rk4_step(problem.integrator, problem.timing.control_rate_hz, problem.airframe.motor_time_constant_s,
                problem.airframe_file);
}

int run_closed_loop(const SimulateOptions& o) {
  if (!o.replay_options_given.empty())
    throw InputError(o.replay_options_given.front() +
                     ": an option of the open-loop replay (--airframe, --rotor-commands); --problem flies a closed loop "
                     "and does not use it");
  const NumberFormat trace_format = parse_number_format(o.trace_precision);
  Problem problem = load_problem(o.problem_file);
  const GainSet gains = gains_to_fly(problem, o.gains_file, stderr_warnings(false));
  apply_flight_overrides(o, problem, gains);
  const ChosenScenario chosen =
      choose_scenario(problem, {o.seed, o.nominal, o.set_file, o.set_scenario, o.validation_sample});
  const std::string out = o.out_dir.empty() ? "results/" + problem.name + "/simulate" : o.out_dir;
  check_output_place(out, "--out");
  const TracedFlight traced = fly_traced(problem, gains, chosen.scenario, out, trace_format, &g_interrupt);
  const std::string gain_set_file = o.gains_file.empty() ? problem.gain_set_file : o.gains_file;
  const nlohmann::ordered_json report = flight_report(problem, gain_set_file, gains, chosen, !o.set_file.empty(), traced);
  write_file_atomically(out + "/metrics.json", report.dump(2) + "\n");
  std::vector<std::string> written = {"trace.csv", "metrics.json"};
  if (o.figures) {
    const FigureSet figures = write_flight_figures(out + "/trace.csv", out, problem.name + ", " + to_string(gains.type) +
                                                                                ", " + chosen.scenario.name());
    written.push_back(std::to_string(figures.files.size()) + " figures");
  }
  throw_if_interrupted();  // a signal after the flight: the files are whole, the status says it came
  if (!o.quiet) {
    const FlightMetrics& m = traced.flight.metrics;
    std::cerr << "quadtune simulate: " << problem.name << " with " << to_string(gains.type) << " under "
              << chosen.scenario.name() << ": " << (m.crashed ? "CRASHED (" + m.crash_reason + ")" : "flown")
              << " and traced in " << traced.wall_s * 1e3 << " ms; position RMS error " << m.position_rms_error_m
              << " m; wrote";
    for (const auto& w : written) std::cerr << " " << w;
    std::cerr << " to " << out << "\n";
  }
  return 0;
}

// One value of an initial-state option: finite and in `range` (docs/commands.md §3).
double initial_value(const std::string& option, double value, const Range& range) {
  if (auto broken = check_number(option, value, range)) throw InputError(option + ": " + broken->message);
  return value;
}
Eigen::VectorXd initial_values(const std::string& option, const std::vector<double>& values, const Range& range) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(values.size()));
  for (std::size_t i = 0; i < values.size(); ++i) v(static_cast<Eigen::Index>(i)) = initial_value(option, values[i], range);
  return v;
}

// The initial state of a replay: at the given position, velocity, attitude (Z-Y-X roll, pitch, yaw),
// body rates and rotor speeds; each defaults to 0, identity and the first command row's speeds.
PlantState<double> replay_initial_state(const SimulateOptions& o, const Airframe& airframe,
                                        const RotorCommandSchedule& commands) {
  PlantState<double> x = state_at_rest<double>(
      initial_values("--position", o.initial_position_m, kInitialPositionRange), commands.speed_radps.front());
  if (!o.initial_velocity_mps.empty())
    velocity_W(x) = initial_values("--velocity", o.initial_velocity_mps, kInitialVelocityRange);
  if (!o.initial_attitude_rad.empty()) {
    const double roll = initial_value("--attitude", o.initial_attitude_rad[0], kRollYawRange);
    const double pitch = initial_value("--attitude", o.initial_attitude_rad[1], kPitchRange);
    const double yaw = initial_value("--attitude", o.initial_attitude_rad[2], kRollYawRange);
    x.segment<4>(state_index::q) = quaternion_from_euler_zyx<double>(roll, pitch, yaw);
  }
  if (!o.initial_rates_radps.empty()) rates_B(x) = initial_values("--body-rates", o.initial_rates_radps, kInitialRateRange);
  if (!o.initial_rotor_speeds_radps.empty())
    rotor_speeds(x) = initial_values("--rotor-speeds", o.initial_rotor_speeds_radps,
                                     Range::closed(airframe.rotor_speed_min_radps, airframe.rotor_speed_max_radps));
  return x;
}

int run_replay(const SimulateOptions& o) {
  if (o.airframe_file.empty() || o.rotor_commands_file.empty())
    throw InputError("--problem FILE flies a closed loop; --airframe FILE --rotor-commands FILE replays commands: give one");
  // The closed loop's options would be ignored: refused.
  for (const auto& [given, option] : {std::pair{!o.gains_file.empty(), "--gains"}, {o.seed >= 0, "--seed"},
                                      {o.nominal, "--nominal"}, {!o.set_file.empty(), "--set"},
                                      {o.set_scenario >= 0, "--scenario"}, {o.validation_sample >= 0, "--validation-sample"}})
    if (given)
      throw InputError(std::string(option) + ": an option of a closed-loop flight (--problem); a replay of rotor "
                       "commands has no controller or scenario and does not use it");
  const NumberFormat trace_format = parse_number_format(o.trace_precision);
  if (auto broken = check_number("control_rate_hz", o.control_rate_hz, kControlRateRangeHz))
    throw InputError("--rate: " + broken->message);
  const Airframe airframe = load_airframe(o.airframe_file);
  RotorCommandLimits limits;
  limits.speed_min_radps = airframe.rotor_speed_min_radps;
  limits.speed_max_radps = airframe.rotor_speed_max_radps;
  limits.airframe_file = o.airframe_file;
  limits.control_rate_hz = o.control_rate_hz;
  const RotorCommandSchedule commands = load_rotor_commands_csv(o.rotor_commands_file, limits);
  if (!o.has_duration && commands.time_s.size() == 1)
    throw InputError(o.rotor_commands_file + ": a single command row: the last row's time is the end of the flight "
                     "(docs/formats.md §10.2): give a later row or --duration");
  FlightTiming timing;
  timing.control_rate_hz = o.control_rate_hz;
  timing.duration_s = o.has_duration ? o.duration_s : commands.end_time_s();
  IntegratorOptions integrator_options;
  apply_integrator_overrides(o, integrator_options);
  enforce_options(timing, integrator_options);
  if (timing.ticks() < 1)
    throw InputError("--duration: the flight must last at least one control period (" + format_number(timing.period_s()) +
                     " s)");
  const PlantState<double> x0 = replay_initial_state(o, airframe, commands);
  warn_rk4_step(integrator_options, timing.control_rate_hz, airframe.motor_time_constant_s, o.airframe_file);

  const std::string out = o.out_dir.empty() ? "results/simulate" : o.out_dir;
  check_output_place(out, "--out");
  const ReplayedFlight replayed =
      fly_replay_traced(airframe, commands, timing, integrator_options, x0, out, trace_format, &g_interrupt);
  const nlohmann::ordered_json summary =
      replay_summary(airframe, o.airframe_file, o.rotor_commands_file, timing, integrator_options, replayed);
  write_file_atomically(out + "/flight.json", summary.dump(2) + "\n");
  if (!o.quiet)
    std::cerr << "quadtune simulate: replayed " << timing.ticks() << " ticks of " << airframe.name << " with "
              << to_string(integrator_options.method) << " in " << replayed.wall_s * 1e3 << " ms; wrote " << out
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
  cmd->add_option("--seed", o->seed, "Scenario seed instead of the problem's")->check(whole_number_in(0L, 1L << 53));
  cmd->add_flag("--nominal", o->nominal, "Fly the nominal plant: no parameter errors, no disturbances");
  cmd->add_option("--set", o->set_file, "Disturbance set (problems/disturbances/*.json) to draw the scenario from");
  cmd->add_option("--scenario", o->set_scenario, "Index k of the set's scenario to fly, from 0")
      ->check(whole_number_in(0L, 1000000L));
  cmd->add_option("--validation-sample", o->validation_sample,
                  "Fly sample K of the problem's validation section (as quadtune validate flew it), from 0")
      ->check(whole_number_in(0L, 1000000L));
  auto* airframe = cmd->add_option("--airframe", o->airframe_file, "Open-loop replay: airframe file (problems/airframes/*.json)");
  auto* rotor_commands = cmd->add_option("--rotor-commands", o->rotor_commands_file,
                  "Open-loop replay: CSV time_s,omega1_radps..omega4_radps (docs/formats.md §10.2). Each row's time must "
                  "be a whole number of control periods (within 1e-3 of a period): the row takes effect at that tick "
                  "and is held until the next row's; the last row's time ends the flight (its speeds are not flown "
                  "unless --duration goes beyond it); speeds in the airframe's [speed_min, speed_max]");
  cmd->add_option("--out", o->out_dir, "Output directory (default results/<problem>/simulate, or results/simulate)")->check(non_empty_path());
  // The numeric options obey the problem file's rules (FlightTiming and IntegratorOptions::validate).
  auto* rate = cmd->add_option("--rate", o->control_rate_hz, "Replay: control (zero-order-hold) rate in Hz, [10, 1e5] [1000]")
                   ->check(decimal_number());
  auto* duration = cmd->add_option("--duration", o->duration_s,
                                   "Flight duration in s, (0, 3600] (default: the problem's, or the last command row's time)")
                       ->check(decimal_number());
  auto* integrator = cmd->add_option("--integrator", o->integrator, "rk4 (fixed step) or cvode (adaptive)")
                         ->check(CLI::IsMember({"rk4", "cvode"}));
  auto* substeps =
      cmd->add_option("--substeps", o->substeps, "RK4 steps per control period, [1, 1000]")->check(whole_number());
  auto* rtol = cmd->add_option("--rtol", o->rtol, "CVODE relative tolerance, [1e-14, 1e-2]")->check(decimal_number());
  auto* atol = cmd->add_option("--atol", o->atol, "CVODE absolute tolerance, [1e-16, 1]")->check(decimal_number());
  auto* position =
      cmd->add_option("--position", o->initial_position_m, "Replay: initial position x y z in m (world, z up), each in [-1e4, 1e4] [0 0 0]")
          ->expected(3)
          ->check(decimal_number());
  auto* velocity = cmd->add_option("--velocity", o->initial_velocity_mps,
                                   "Replay: initial velocity vx vy vz in m/s (world), each in [-100, 100] [0 0 0]")
                       ->expected(3)
          ->check(decimal_number());
  auto* attitude = cmd->add_option("--attitude", o->initial_attitude_rad,
                                   "Replay: initial attitude roll pitch yaw in rad (Z-Y-X: R = Rz(yaw) Ry(pitch) Rx(roll)), "
                                   "roll and yaw in [-pi, pi], pitch in [-pi/2, pi/2] [0 0 0]")
                       ->expected(3)
          ->check(decimal_number());
  auto* body_rates = cmd->add_option("--body-rates", o->initial_rates_radps,
                                     "Replay: initial body rates p q r in rad/s, each in [-100, 100] [0 0 0]")
                         ->expected(3)
          ->check(decimal_number());
  auto* rotor_speeds = cmd->add_option("--rotor-speeds", o->initial_rotor_speeds_radps,
                                       "Replay: initial rotor speeds w1 w2 w3 w4 in rad/s, each in the airframe's "
                                       "[speed_min, speed_max] [the first command row's]")
                           ->expected(4)
          ->check(decimal_number());
  cmd->add_option("--trace-precision", o->trace_precision,
                  "Numbers of trace.csv: 10 (printf %.10g, the default) or full (shortest text that reads back to the "
                  "same double)")
      ->check(CLI::IsMember({"10", "full"}));
  cmd->add_flag("!--no-figures", o->figures, "Do not draw the figures");
  cmd->add_flag("--quiet", o->quiet, "Print nothing on success");
  cmd->callback([&run, o, rate, duration, integrator, substeps, rtol, atol, airframe, rotor_commands, position, velocity,
                 attitude, body_rates, rotor_speeds] {
    o->replay_options_given.clear();
    for (const CLI::Option* replay_option : {airframe, rotor_commands, position, velocity, attitude, body_rates, rotor_speeds})
      if (replay_option->count() > 0) o->replay_options_given.push_back(replay_option->get_name());
    o->has_rate = rate->count() > 0;
    o->has_duration = duration->count() > 0;
    o->has_integrator = integrator->count() > 0;
    o->has_substeps = substeps->count() > 0;
    o->has_rtol = rtol->count() > 0;
    o->has_atol = atol->count() > 0;
    // Ctrl-C or SIGTERM stops the flight at the next control period: no partial trace is left.
    run = [o] {
      return run_interruptible("simulate", "no partial file left", [&o] {
        return o->problem_file.empty() ? run_replay(*o) : run_closed_loop(*o);
      });
    };
  });
}

}  // namespace quadtune::cli
