// quadtune simulate: fly an airframe and write the trace.
// Open-loop replay: --rotor-commands FILE flies a CSV of commanded rotor speeds.
#include <chrono>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "quadtune/io/airframe_file.hpp"
#include "quadtune/io/csv.hpp"
#include "quadtune/io/output_files.hpp"
#include "quadtune/io/strict_json.hpp"
#include "quadtune/sim/open_loop.hpp"

namespace quadtune::cli {
namespace {

struct SimulateOptions {
  std::string airframe_file;
  std::string rotor_commands_file;
  std::string out_dir = "results/simulate";
  double control_rate_hz = 1000.0;
  double duration_s = 0.0;  // 0: the command schedule's last time
  std::string integrator = "rk4";
  int substeps = 1;
  double rtol = IntegratorOptions{}.cvode_rtol;
  double atol = IntegratorOptions{}.cvode_atol;
  std::vector<double> initial_position_m{0.0, 0.0, 0.0};
  bool quiet = false;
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

int run_simulate(const SimulateOptions& o) {
  // Everything is read and checked before anything is written.
  if (o.rotor_commands_file.empty())
    throw InputError("--rotor-commands: required (closed-loop flights come with the controller)");
  const Airframe airframe = load_airframe(o.airframe_file);
  const RotorCommandSchedule commands = load_rotor_commands_csv(o.rotor_commands_file);
  FlightTiming timing;
  timing.control_rate_hz = o.control_rate_hz;
  timing.duration_s = o.duration_s > 0.0 ? o.duration_s : commands.end_time_s();
  if (timing.ticks() < 1)
    throw InputError("--duration: the flight must last at least one control period (" +
                     std::to_string(timing.period_s()) + " s)");
  IntegratorOptions integrator_options;
  integrator_options.method = o.integrator == "cvode" ? IntegratorMethod::cvode : IntegratorMethod::rk4;
  integrator_options.rk4_substeps = o.substeps;
  integrator_options.cvode_rtol = o.rtol;
  integrator_options.cvode_atol = o.atol;

  const PlantModel model = PlantModel::from_airframe(airframe);
  const Eigen::Vector3d p0(o.initial_position_m[0], o.initial_position_m[1], o.initial_position_m[2]);
  const PlantState<double> x0 =
      state_at_rest<double>(p0, clipped_rotor_command<double>(model, commands.at(0.0)));
  auto integrator = make_integrator(model, integrator_options);

  const auto start = std::chrono::steady_clock::now();
  const OpenLoopTrace trace = fly_open_loop(x0, commands, timing, *integrator);
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  nlohmann::json summary = {
      {"airframe", airframe.name},
      {"airframe_file", o.airframe_file},
      {"rotor_commands_file", o.rotor_commands_file},
      {"control_rate_hz", timing.control_rate_hz},
      {"duration_s", timing.duration_s},
      {"ticks", timing.ticks()},
      {"integrator",
       {{"method", o.integrator},
        {"rk4_substeps", o.substeps},
        {"cvode_rtol", o.rtol},
        {"cvode_atol", o.atol},
        {"steps", integrator->stats().steps},
        {"rhs_evaluations", integrator->stats().rhs_evaluations}}},
      {"final_state", state_json(trace.state.back())}};

  ensure_directory(o.out_dir);
  write_file_atomically(o.out_dir + "/trace.csv", open_loop_trace_csv(trace));
  write_file_atomically(o.out_dir + "/flight.json", summary.dump(2) + "\n");
  if (!o.quiet)
    std::cerr << "quadtune simulate: " << timing.ticks() << " ticks of " << airframe.name << " with " << o.integrator
              << " in " << wall_s * 1e3 << " ms; wrote " << o.out_dir << "/trace.csv and flight.json\n";
  return 0;
}

}  // namespace

void add_simulate_command(CLI::App& app, Action& run) {
  auto options = std::make_shared<SimulateOptions>();
  CLI::App* cmd = app.add_subcommand("simulate", "Fly an airframe and write its state trace (CSV) and a summary (JSON)");
  cmd->add_option("--airframe", options->airframe_file, "Airframe file (problems/airframes/*.json)")->required();
  cmd->add_option("--rotor-commands", options->rotor_commands_file,
                  "Open-loop replay: CSV time_s,omega1_radps..omega4_radps, each row held until the next");
  cmd->add_option("--out", options->out_dir, "Output directory")->capture_default_str();
  cmd->add_option("--rate", options->control_rate_hz, "Control (zero-order-hold) rate in Hz")
      ->capture_default_str()->check(CLI::Range(1.0, 1e6));
  cmd->add_option("--duration", options->duration_s, "Flight duration in s (default: the last command row's time)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--integrator", options->integrator, "rk4 (fixed step) or cvode (adaptive)")
      ->capture_default_str()->check(CLI::IsMember({"rk4", "cvode"}));
  cmd->add_option("--substeps", options->substeps, "RK4 steps per control period")
      ->capture_default_str()->check(CLI::Range(1, 100000));
  cmd->add_option("--rtol", options->rtol, "CVODE relative tolerance")->capture_default_str()->check(CLI::Range(1e-14, 1e-1));
  cmd->add_option("--atol", options->atol, "CVODE absolute tolerance")->capture_default_str()->check(CLI::Range(1e-16, 1.0));
  cmd->add_option("--position", options->initial_position_m, "Initial position x y z in m (world, z up)")
      ->expected(3)->capture_default_str();
  cmd->add_flag("--quiet", options->quiet, "Print nothing on success");
  cmd->callback([&run, options] { run = [options] { return run_simulate(*options); }; });
}

}  // namespace quadtune::cli
