#pragma once
// How a run of the workflow layer stops for a signal (docs/commands.md §2.1):
// the command's handler (cli/interrupt.hpp) sets a flag to the signal's number; the run
// looks at it between evaluations, flights and files and throws Interrupted. A null flag is
// never set.
#include <atomic>
#include <stdexcept>
#include <string>

namespace quadtune {

// Thrown where a run stops for a signal; the command catches it and returns 128 + the signal.
struct Interrupted : std::runtime_error {
  explicit Interrupted(int s) : std::runtime_error("interrupted by signal " + std::to_string(s)), signal(s) {}
  int signal;
};

inline void throw_if_interrupted(const std::atomic<int>* flag) {
  if (flag != nullptr)
    if (const int s = flag->load()) throw Interrupted(s);
}

}  // namespace quadtune
