#pragma once
// Command-line arguments of the bench commands (robust_tune, optimizer_race, compare_se3): a count is
// read whole or refused, an option they do not know is refused, so a typo ends with a message naming
// the argument and exit status 2 (bench_main), never with an uncaught exception.
#include <charconv>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <string_view>

#include "quadtune/core/strict_json.hpp"

namespace quadtune::bench {

// A command line the bench command cannot read; bench_main prints it with the usage.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The whole of `text` as an integer in [min, max], or a UsageError naming `what` and the rule.
inline int parse_int(std::string_view text, const std::string& what, int min, int max) {
  int value = 0;
  const char* end = text.data() + text.size();
  const auto [stop, error] = std::from_chars(text.data(), end, value);
  if (text.empty() || error != std::errc() || stop != end || value < min || value > max)
    throw UsageError(what + ": \"" + std::string(text) + "\" is not a whole number in [" + std::to_string(min) + ", " +
                     std::to_string(max) + "]");
  return value;
}

// Runs body(): --help or -h anywhere prints `usage` and returns 0; a UsageError prints its message and
// the usage, an InputError (a problem file's) its message, each returning 2.
template <class Body>
int bench_main(int argc, char** argv, const char* usage, Body&& body) {
  for (int i = 1; i < argc; ++i)
    if (std::string_view(argv[i]) == "--help" || std::string_view(argv[i]) == "-h") {
      std::fputs(usage, stdout);
      return 0;
    }
  try {
    return body();
  } catch (const UsageError& e) {
    std::fprintf(stderr, "%s: %s\n%s", argv[0], e.what(), usage);
  } catch (const InputError& e) {
    std::fprintf(stderr, "%s: %s\n", argv[0], e.what());
  }
  return 2;
}

}  // namespace quadtune::bench
