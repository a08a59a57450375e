#pragma once
// Progress of a tuning run on stderr: a progress bar on a terminal, plain lines otherwise (every
// 2 s and at each stage's end), nothing with --quiet.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>

#include "quadtune/tune/tuner.hpp"

namespace quadtune::cli {

// "[####......]": 30 cells, `fraction` of them filled (clamped to [0, 1]).
inline std::string progress_bar(double fraction) {
  const int filled = static_cast<int>(30 * std::clamp(fraction, 0.0, 1.0));
  return "[" + std::string(static_cast<std::size_t>(filled), '#') + std::string(static_cast<std::size_t>(30 - filled), '.') + "]";
}

class StderrProgress final : public ProgressSink {
 public:
  explicit StderrProgress(bool quiet) : quiet_(quiet), terminal_(::isatty(2) == 1) {}

  void stage_started(int stage, const StageSpec& spec) override {
    if (quiet_ || stage == 0) return;
    end_line();
    if (spec.kind == OptimizerKind::nlopt)
      std::fprintf(stderr, "stage %d: %s (budget %ld evaluations, %.0f s)\n", stage, spec.describe().c_str(),
                   spec.max_evaluations, spec.max_time_s);
    else
      std::fprintf(stderr, "stage %d: %s (budget %d iterations, %.0f s)\n", stage, spec.describe().c_str(),
                   spec.max_iterations, spec.max_time_s);
    last_print_ = -1e9;
  }

  void evaluated(const HistoryRow& row, double best, const StageSpec& spec, long stage_evals, double elapsed) override {
    if (quiet_ || row.stage == 0) return;
    const double rate = elapsed > 0 ? static_cast<double>(stage_evals) / elapsed : 0.0;
    const long budget = spec.kind == OptimizerKind::nlopt ? spec.max_evaluations : 0;
    double left = spec.max_time_s - elapsed;
    if (budget > 0 && rate > 0) left = std::min(left, static_cast<double>(budget - stage_evals) / rate);
    const double fraction = budget > 0 ? static_cast<double>(stage_evals) / static_cast<double>(budget)
                                       : std::min(1.0, elapsed / spec.max_time_s);
    if (terminal_) {
      std::fprintf(stderr, "\r  %s %5ld evals  best %.6g  %.1f evals/s  ~%.0f s left   ", progress_bar(fraction).c_str(),
                   stage_evals, best, rate, std::max(0.0, left));
      open_line_ = true;
    } else if (elapsed - last_print_ >= 2.0) {
      std::fprintf(stderr, "  %ld evaluations, best cost %.6g, %.1f evaluations/s, about %.0f s left\n", stage_evals, best,
                   rate, std::max(0.0, left));
      last_print_ = elapsed;
    }
  }

  void finished() override { end_line(); }

 private:
  void end_line() {
    if (open_line_) std::fputc('\n', stderr);
    open_line_ = false;
  }
  bool quiet_, terminal_;
  bool open_line_ = false;
  double last_print_ = -1e9;
};

}  // namespace quadtune::cli
