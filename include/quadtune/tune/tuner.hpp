#pragma once
// The optimizer pipeline: stages (NLopt, Ceres) run one after another, each from the best point
// found so far. Every evaluation is recorded (the history CSV) and reported to a progress sink.
#include <atomic>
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
  // Ceres with the Jet Jacobian: evaluations whose Jacobian was not finite (given to Ceres as zero)
  // and whose residuals were not finite (failed steps). report.json lists them when not zero.
  long nonfinite_jacobians = 0, failed_steps = 0;
  // Ceres with the Jet Jacobian: the coordinates held on their bounds (docs/cost.md §5.2), in
  // order; report.json lists their labels when there are any.
  std::vector<int> held_on_bounds;
};

// Told after every evaluation: the row, the best cost so far, the stage's budget.
struct ProgressSink {
  virtual ~ProgressSink() = default;
  virtual void stage_started(int stage, const StageSpec& spec) = 0;
  virtual void evaluated(const HistoryRow& row, double best_cost, const StageSpec& spec, long stage_evaluations,
                         double stage_elapsed_s) = 0;
  virtual void finished() = 0;
};

// One evaluation's whole result, bit for bit: what the journal of a run holds (docs/formats.md
// §9), so that an interrupted run can be replayed to the point it reached and go on from there.
struct JournalEntry {
  enum Kind : std::uint8_t { kCost = 0, kResiduals = 1 };
  Kind kind = kCost;  // TuningRun::evaluate (NLopt) or TuningRun::residuals (Ceres)
  bool gradient = false;  // the gradient or Jacobian was asked for
  std::vector<double> theta;
  Evaluation evaluation;
  std::vector<double> residuals, jacobian;  // kind residuals: all scenarios', row-major Jacobian
  bool time_up = false;  // the verdict of the stage's time budget after this evaluation
  double elapsed_s = 0.0, stage_elapsed_s = 0.0;
};

// Where the entries go as they are made, and where a resumed run takes them back from.
class EvaluationJournal {
 public:
  virtual ~EvaluationJournal() = default;
  // The next recorded entry to replay, or false when the record is exhausted (then flown).
  virtual bool next(JournalEntry& entry) = 0;
  // Appends an entry (replayed ones too: the new journal is whole).
  virtual void append(const JournalEntry& entry) = 0;
};

// How a run may be stopped and what it remembers.
struct PipelineControl {
  // Set (to the signal's number) by a signal handler: the run stops after the evaluation in
  // flight, keeping its best point; null: never interrupted.
  const std::atomic<int>* interrupt = nullptr;
  EvaluationJournal* journal = nullptr;  // null: no journal
};

// Records every evaluation and the best point. Optimizer stages evaluate through it.
class TuningRun {
 public:
  TuningRun(const TuningCost& cost, ProgressSink* progress, const PipelineControl& control = {});

  Evaluation evaluate(const std::vector<double>& theta, bool gradient);
  // All scenarios' residuals (S x m) and, with jacobian, their row-major (S m) x n Jacobian, as
  // one evaluation (Ceres' residual block); replayed from the journal while it lasts.
  Evaluation residuals(const std::vector<double>& theta, bool jacobian, std::vector<double>& r, std::vector<double>& J);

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
  // A signal asked the run to stop (the same verdict on every process, like time_up); it is
  // looked at after each evaluation. Returns the signal's number, 0 when none.
  int interrupted() const { return interrupted_; }
  // Rows of the history replayed from the journal.
  long replayed() const { return replayed_; }

 private:
  // The journal's next entry if it matches this request (else an error), or false.
  bool replay(JournalEntry::Kind kind, const std::vector<double>& theta, bool gradient, JournalEntry& entry);
  void record(const std::vector<double>& theta, const Evaluation& e, bool gradient, const JournalEntry* replayed);
  void journal(JournalEntry entry);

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
  int interrupted_ = 0;
  PipelineControl control_;
  bool replaying_ = true;
  long replayed_ = 0;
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
  int interrupted = 0;  // the signal that stopped the run before its stages ended; 0: it ran to the end
  long replayed = 0;    // evaluations taken from the journal of an earlier run (--resume)
};

// A stage's stop reason when a signal stopped it, and that of the stages it kept from running.
inline constexpr const char* kInterrupted = "INTERRUPTED";
inline constexpr const char* kNotRun = "NOT_RUN (interrupted before the stage)";

TuningResult run_pipeline(const TuningCost& cost, const std::vector<StageSpec>& stages, std::uint64_t seed,
                          ProgressSink* progress, const PipelineControl& control = {});

}  // namespace quadtune
