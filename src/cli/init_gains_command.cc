// quadtune init-gains: a hand-chosen starting gain set for an airframe (src/sim/starting_gains.cc).
#include <iostream>

#include "cli/commands.hpp"
#include "quadtune/core/rules.hpp"
#include "quadtune/io/airframe_file.hpp"
#include "quadtune/runtime/gain_set_file.hpp"
#include "quadtune/io/output_files.hpp"
#include "quadtune/sim/starting_gains.hpp"

namespace quadtune::cli {

void add_init_gains_command(CLI::App& app, Action& run) {
  struct Options {
    std::string airframe, controller = "nntsmc", mode = "attitude", out;
    double rate = 1000.0;
    bool force = false;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand("init-gains", "Write a hand-chosen starting gain set for an airframe");
  cmd->add_option("--airframe", o->airframe, "Airframe file")->required();
  cmd->add_option("--controller", o->controller, "nntsmc, smc, annc, pid or se3 (position mode only)")
      ->capture_default_str()->check(CLI::IsMember({"nntsmc", "smc", "annc", "pid", "se3"}));
  cmd->add_option("--mode", o->mode, "attitude or position")->capture_default_str()->check(CLI::IsMember({"attitude", "position"}));
  cmd->add_option("--rate", o->rate, "Control rate in Hz, [10, 1e5]")->capture_default_str()->check(decimal_number());
  cmd->add_option("--out", o->out, "Gain-set file to write")->check(non_empty_path())->required();
  cmd->add_flag("--force", o->force, "Overwrite an existing --out file");
  cmd->callback([&run, o] {
    run = [o] {
      if (const RuleCheck broken = check_number("control_rate_hz", o->rate, kControlRateRangeHz))
        throw InputError("--rate: " + broken->message);
      const Airframe airframe = load_airframe(o->airframe);
      check_output_file(o->out, o->force, "--out");  // after the airframe: it must not be the airframe
      const ControllerType type = o->controller == "nntsmc" ? ControllerType::nntsmc
                                  : o->controller == "smc"  ? ControllerType::smc
                                  : o->controller == "annc" ? ControllerType::annc
                                  : o->controller == "se3"  ? ControllerType::se3
                                                            : ControllerType::pid;
      const FlightMode mode = o->mode == "attitude" ? FlightMode::attitude : FlightMode::position;
      write_output_file(o->out, gain_set_to_string(starting_gain_set(airframe, type, mode, o->rate)));
      return 0;
    };
  });
}

}  // namespace quadtune::cli
