#pragma once
// Each subcommand registers itself on the CLI11 app and sets `run` to its action when chosen.
// Exit status: 0 success, 1 a failure of the run itself, 2 bad input (nothing written).
#include <CLI/CLI.hpp>
#include <functional>

namespace quadtune::cli {

using Action = std::function<int()>;

void add_simulate_command(CLI::App& app, Action& run);
void add_init_gains_command(CLI::App& app, Action& run);
void add_tune_command(CLI::App& app, Action& run);
void add_validate_command(CLI::App& app, Action& run);  // and merge
void add_schema_command(CLI::App& app, Action& run);
void add_export_command(CLI::App& app, Action& run);
void add_compare_command(CLI::App& app, Action& run);

}  // namespace quadtune::cli
