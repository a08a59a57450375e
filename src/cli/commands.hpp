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

// The text of a whole number in decimal digits ("+2" as 2); false for anything else ("", "2.5",
// "0x10", which CLI11 would read as 16, a number beyond a long).
inline bool parse_whole_number(const std::string& text, long& value) {
  const char* begin = text.data() + (text.size() > 1 && text[0] == '+' && text[1] != '-' ? 1 : 0);
  const char* end = text.data() + text.size();
  const auto [stop, error] = std::from_chars(begin, end, value);
  return begin != end && error == std::errc() && stop == end;
}

// An integer option's rule: --threads 2.5 is refused as "--threads: "2.5" is not a whole number in
// [1, 256]" (CLI11's Range calls anything it cannot convert out of range).
inline CLI::Validator whole_number_in(long min, long max) {
  const std::string rule = "a whole number in [" + std::to_string(min) + ", " + std::to_string(max) + "]";
  return CLI::Validator(
      [min, max, rule](std::string& text) -> std::string {
        long value = 0;
        if (!parse_whole_number(text, value) || value < min || value > max) return "\"" + text + "\" is not " + rule;
        return std::string();
      },
      rule);
}

// An integer option whose range the command checks itself (with the rule of its problem field):
// the text must be a whole number in decimal digits.
inline CLI::Validator whole_number() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        long value = 0;
        return parse_whole_number(text, value) ? std::string() : "\"" + text + "\" is not a whole number";
      },
      "a whole number");
}

// A real-valued option's text: a decimal number ("1", "-2.5", "1e-3", "+4"; "nan" and "inf" pass
// here and are refused by the option's range). CLI11 took "" for 0 and read "0x10" as 16.
inline CLI::Validator decimal_number() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        double value = 0.0;
        const char* begin = text.data() + (text.size() > 1 && text[0] == '+' && text[1] != '-' ? 1 : 0);
        const char* end = text.data() + text.size();
        const auto [stop, error] = std::from_chars(begin, end, value, std::chars_format::general);
        if (begin == end || stop != end || error == std::errc::invalid_argument)
          return "\"" + text + "\" is not a decimal number";
        return std::string();
      },
      "a decimal number");
}

// A path option given as "": refused (it used to mean "not given", the default path).
inline CLI::Validator non_empty_path() {
  return CLI::Validator([](std::string& text) { return text.empty() ? std::string("an empty path: give one") : std::string(); },
                        "PATH");
}

void add_simulate_command(CLI::App& app, Action& run);
void add_init_gains_command(CLI::App& app, Action& run);
void add_tune_command(CLI::App& app, Action& run);
void add_validate_command(CLI::App& app, Action& run);  // and merge
void add_schema_command(CLI::App& app, Action& run);
void add_export_command(CLI::App& app, Action& run);
void add_compare_command(CLI::App& app, Action& run);
void add_robust_command(CLI::App& app, Action& run);

// What quadtune --version prints: version, commit, build type, the dependencies' versions.
std::string version_text();

}  // namespace quadtune::cli
