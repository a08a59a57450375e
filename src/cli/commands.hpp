#pragma once
// Each subcommand registers itself on the CLI11 app and sets `run` to its action when chosen.
// Exit status: 0 success, 1 a failure of the run itself, 2 bad input (nothing written).
#include <CLI/CLI.hpp>
#include <charconv>
#include <functional>
#include <string>
#include <system_error>

namespace quadtune::cli {

using Action = std::function<int()>;

// An integer option's rule: --threads 2.5 is refused as "--threads: "2.5" is not a whole number in
// [1, 256]" (CLI11's Range calls anything it cannot convert out of range).
inline CLI::Validator whole_number_in(long min, long max) {
  const std::string rule = "a whole number in [" + std::to_string(min) + ", " + std::to_string(max) + "]";
  return CLI::Validator(
      [min, max, rule](std::string& text) -> std::string {
        long value = 0;
        const char* begin = text.data() + (text.size() > 1 && text[0] == '+' ? 1 : 0);  // "+2" as 2
        const char* end = text.data() + text.size();
        const auto [stop, error] = std::from_chars(begin, end, value);
        if (begin == end || error != std::errc() || stop != end || value < min || value > max)
          return "\"" + text + "\" is not " + rule;
        return std::string();
      },
      rule);
}

void add_simulate_command(CLI::App& app, Action& run);
void add_init_gains_command(CLI::App& app, Action& run);
void add_tune_command(CLI::App& app, Action& run);
void add_validate_command(CLI::App& app, Action& run);  // and merge
void add_schema_command(CLI::App& app, Action& run);
void add_export_command(CLI::App& app, Action& run);
void add_compare_command(CLI::App& app, Action& run);

}  // namespace quadtune::cli
