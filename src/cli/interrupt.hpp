#pragma once
// Ctrl-C (SIGINT) and SIGTERM during tune and validate (docs/commands.md §2.1):
// the handler only sets a flag; the run looks at it between evaluations or flights, stops, writes
// what it keeps and exits with 128 + the signal's number (130 for SIGINT, 143 for SIGTERM). A
// second signal ends the process at once (the default action is restored by the first).
#include <atomic>
#include <csignal>
#include <iostream>

#include "quadtune/workflow/interruption.hpp"

namespace quadtune::cli {

// The signal that asked the run to stop, 0 while none has.
inline std::atomic<int> g_interrupt{0};
static_assert(std::atomic<int>::is_always_lock_free, "the signal handler needs a lock-free flag");

extern "C" inline void quadtune_on_interrupt(int signal) {
  g_interrupt.store(signal);
  std::signal(signal, SIG_DFL);  // async-signal-safe: the next one stops the process
}

// The exit status of a run a signal stopped.
inline int interrupted_status(int signal) { return 128 + signal; }

// Thrown where a run stops for a signal (quadtune/workflow/interruption.hpp); the command catches
// it and returns interrupted_status.
using quadtune::Interrupted;

inline void throw_if_interrupted() { quadtune::throw_if_interrupted(&g_interrupt); }

// Installs the handler for SIGINT and SIGTERM while in scope, and restores what was there.
class InterruptHandler {
 public:
  InterruptHandler() {
    g_interrupt.store(0);
    struct sigaction action {};
    action.sa_handler = quadtune_on_interrupt;
    sigemptyset(&action.sa_mask);
    action.sa_flags = SA_RESTART;  // reads from gnuplot and the like go on
    sigaction(SIGINT, &action, &old_int_);
    sigaction(SIGTERM, &action, &old_term_);
  }
  ~InterruptHandler() {
    sigaction(SIGINT, &old_int_, nullptr);
    sigaction(SIGTERM, &old_term_, nullptr);
  }
  InterruptHandler(const InterruptHandler&) = delete;
  InterruptHandler& operator=(const InterruptHandler&) = delete;

 private:
  struct sigaction old_int_ {}, old_term_ {};
};

// Runs `body` with the handler installed: a signal stops it at the next look at the flag (any
// exception while the flag is set: a gnuplot killed by the same Ctrl-C fails too), the command
// says so and what it leaves (`left`), and the exit status is 128 + the signal.
template <typename Body>
int run_interruptible(const char* command, const char* left, Body body) {
  InterruptHandler handler;
  try {
    return body();
  } catch (const std::exception&) {
    const int signal = g_interrupt.load();
    if (signal == 0) throw;
    std::cerr << "quadtune " << command << ": interrupted by signal " << signal << "; " << left << "\n";
    return interrupted_status(signal);
  }
}

}  // namespace quadtune::cli
