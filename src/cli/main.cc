// quadtune: tune, validate and deploy NN-TSMC gains for quadrotors. See README.md.
#include <iostream>

#include "cli/commands.hpp"
#include "quadtune/core/strict_json.hpp"

int main(int argc, char** argv) {
  CLI::App app{"quadtune: tune, validate and deploy the gains of an NN-TSMC quadrotor controller"};
  app.require_subcommand(1);
  quadtune::cli::Action run;
  quadtune::cli::add_simulate_command(app, run);
  quadtune::cli::add_init_gains_command(app, run);
  quadtune::cli::add_tune_command(app, run);
  quadtune::cli::add_validate_command(app, run);
  quadtune::cli::add_schema_command(app, run);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  }
  try {
    return run();
  } catch (const quadtune::InputError& e) {
    std::cerr << "quadtune: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "quadtune: failed: " << e.what() << "\n";
    return 1;
  }
}
