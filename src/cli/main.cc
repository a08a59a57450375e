// quadtune: tune, validate and deploy NN-TSMC gains for quadrotors. See README.md.
#include <csignal>
#include <iostream>
#include <optional>
#include <string>

#include "cli/commands.hpp"
#include "cli/mpi_world.hpp"
#include "quadtune/core/strict_json.hpp"

int main(int argc, char** argv) {
  // A closed terminal pipe (`quadtune tune ... 2>&1 | head -1`) must not kill a run before it writes
  // its results: a failed write to the terminal is then only a failed write (iostreams set badbit).
  std::signal(SIGPIPE, SIG_IGN);
  std::optional<quadtune::cli::MpiWorld> started;  // one rank unless started by mpirun
  try {
    started.emplace(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "quadtune: failed: " << e.what() << "\n";
    return 1;
  }
  const quadtune::cli::MpiWorld& world = *started;
  quadtune::cli::set_mpi_world(&world);
  CLI::App app{"quadtune: tune, validate and deploy the gains of an NN-TSMC quadrotor controller"};
  app.require_subcommand(0, 1);
  app.set_version_flag("--version", quadtune::cli::version_text());
  // CLI11's own refusals (an option's type, range or set, a missing option) begin as ours do.
  app.failure_message([](const CLI::App*, const CLI::Error& e) {
    return "quadtune: error: " + std::string(e.what()) + "\nRun with --help for more information.\n";
  });
  quadtune::cli::Action run;
  quadtune::cli::add_simulate_command(app, run);
  quadtune::cli::add_init_gains_command(app, run);
  quadtune::cli::add_tune_command(app, run);
  quadtune::cli::add_validate_command(app, run);
  quadtune::cli::add_schema_command(app, run);
  quadtune::cli::add_export_command(app, run);
  quadtune::cli::add_compare_command(app, run);
  quadtune::cli::add_robust_command(app, run);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  }
  if (!run) {  // neither a command nor --version
    std::cerr << "quadtune: error: a command is required\nRun with --help for more information.\n";
    return 2;
  }
  try {
    return run();
  } catch (const quadtune::InputError& e) {
    if (world.rank() == 0) std::cerr << "quadtune: error: " << e.what() << "\n";
    if (world.size() > 1) world.abort(2);
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "quadtune: failed" << (world.size() > 1 ? " on rank " + std::to_string(world.rank()) : "") << ": "
              << e.what() << "\n";
    if (world.size() > 1) world.abort(1);
    return 1;
  }
}
