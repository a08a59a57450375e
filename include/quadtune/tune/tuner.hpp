#pragma once
// The optimizer pipeline: stages (NLopt, Ceres) run one after another, each from the best point
// found so far. Every evaluation is recorded (the history CSV) and reported to a progress sink.
#include <chrono>
#include <functional>
#include <string>
#include <vector>

#include "quadtune/tune/tuning_cost.hpp"

namespace quadtune {

struct HistoryRow {
  long evaluation = 0;
  int stage = 0;
  bool gradient = false;
  std::vector<double> theta;
  CostTerms terms;
  double cost = 0.0;
  int crashed = 0;
  double wall_s = 0.0;  // since the tuning started
};

struct StageResult {
  std::string optimizer;
  long evaluations = 0;
  double best_cost = 0.0;
  std::string stop_reason;
  double wall_s = 0.0;
};

// Told after every evaluation: the row, the best cost so far, the stage's budget.
struct ProgressSink {
  virtual ~ProgressSink() = default;
  virtual void stage_started(int stage, const StageSpec& spec) = 0;
  virtual void evaluated(const HistoryRow& row, double best_cost, const StageSpec& spec, long stage_evaluations,
                         double stage_elapsed_s) = 0;
  virtual void finished() = 0;
};

// Records every evaluation and the best point. Optimizer stages evaluate through it.
class TuningRun {
 public:
  TuningRun(const TuningCost& cost, ProgressSink* progress);

  Evaluation evaluate(const std::vector<double>& theta, bool gradient);
  // Records an evaluation made elsewhere (Ceres' residual blocks).
  void record(const std::vector<double>& theta, const Evaluation& e, bool gradient);

  const TuningCost& cost() const { return cost_; }
  const std::vector<double>& best_theta() const { return best_theta_; }
  double best_cost() const { return best_cost_; }
  const Evaluation& best() const { return best_; }
  const std::vector<HistoryRow>& history() const { return history_; }
  long stage_evaluations() const { return stage_evaluations_; }

  void begin_stage(int stage, const StageSpec& spec);
  double stage_elapsed_s() const;
  double elapsed_s() const;
  // The stage's max_time_s has passed, on process 0's clock as of the last evaluation: the same
  // verdict on every process of a job (tune/process_group.hpp), so all stop at the same evaluation.
  bool time_up() const { return time_up_; }

 private:
  const TuningCost& cost_;
  ProgressSink* progress_;
  std::vector<HistoryRow> history_;
  std::vector<double> best_theta_;
  double best_cost_ = 1e300;
  Evaluation best_;
  int stage_ = 0;
  const StageSpec* stage_spec_ = nullptr;
  long stage_evaluations_ = 0;
  bool time_up_ = false;
  std::chrono::steady_clock::time_point start_, stage_start_;
};

StageResult run_nlopt_stage(TuningRun& run, const StageSpec& spec, std::uint64_t seed);
StageResult run_ceres_stage(TuningRun& run, const StageSpec& spec);

struct TuningResult {
  std::vector<double> start_theta, best_theta;
  Evaluation start, best;
  std::vector<StageResult> stages;
  std::vector<HistoryRow> history;
  double wall_s = 0.0;
};

TuningResult run_pipeline(const TuningCost& cost, const std::vector<StageSpec>& stages, std::uint64_t seed,
                          ProgressSink* progress);

}  // namespace quadtune
