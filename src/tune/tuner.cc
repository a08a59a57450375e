#include "quadtune/tune/tuner.hpp"

#include <cstring>
#include <stdexcept>

namespace quadtune {
namespace {

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

}  // namespace

TuningRun::TuningRun(const TuningCost& cost, ProgressSink* progress, const PipelineControl& control)
    : cost_(cost), progress_(progress), control_(control), start_(std::chrono::steady_clock::now()),
      stage_start_(start_) {}

double TuningRun::elapsed_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}
double TuningRun::stage_elapsed_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - stage_start_).count();
}

void TuningRun::begin_stage(int stage, const StageSpec& spec) {
  stage_ = stage;
  stage_spec_ = &spec;
  stage_evaluations_ = 0;
  time_up_ = false;
  stage_start_ = std::chrono::steady_clock::now();
  if (progress_) progress_->stage_started(stage, spec);
}

bool TuningRun::replay(JournalEntry::Kind kind, const std::vector<double>& theta, bool gradient, JournalEntry& entry) {
  if (!replaying_ || control_.journal == nullptr) return false;
  if (!control_.journal->next(entry)) {
    replaying_ = false;
    return false;
  }
  // The optimizers are deterministic: the same inputs ask for the same points, bit for bit. A
  // different request means the journal is not this run's (docs/formats.md §9).
  if (entry.kind != kind || entry.gradient != gradient || !same_bits(entry.theta, theta))
    throw std::runtime_error("the tuning journal does not match this run at evaluation " +
                             std::to_string(history_.size() + 1) +
                             " (it asks for another point): it was written by another build or another run");
  return true;
}

Evaluation TuningRun::evaluate(const std::vector<double>& theta, bool gradient) {
  JournalEntry entry;
  if (replay(JournalEntry::kCost, theta, gradient, entry)) {
    record(theta, entry.evaluation, gradient, &entry);
    return entry.evaluation;
  }
  Evaluation e = cost_.evaluate(theta, gradient);
  record(theta, e, gradient, nullptr);
  if (control_.journal) {
    entry.kind = JournalEntry::kCost;
    entry.gradient = gradient;
    entry.theta = theta;
    entry.evaluation = e;
    journal(std::move(entry));
  }
  return e;
}

Evaluation TuningRun::residuals(const std::vector<double>& theta, bool jacobian, std::vector<double>& r,
                                std::vector<double>& J) {
  JournalEntry entry;
  if (replay(JournalEntry::kResiduals, theta, jacobian, entry)) {
    r = entry.residuals;
    J = entry.jacobian;
    record(theta, entry.evaluation, jacobian, &entry);
    return entry.evaluation;
  }
  std::vector<std::vector<double>> jacobians;
  const auto results = cost_.all_residuals(theta.data(), jacobian ? &jacobians : nullptr);
  r.clear();
  J.clear();
  for (std::size_t s = 0; s < results.size(); ++s) {
    r.insert(r.end(), results[s].residuals.begin(), results[s].residuals.end());
    if (jacobian) J.insert(J.end(), jacobians[s].begin(), jacobians[s].end());
  }
  const Evaluation e = cost_.combine(results, jacobian ? &jacobians : nullptr);
  record(theta, e, jacobian, nullptr);
  if (control_.journal) {
    entry.kind = JournalEntry::kResiduals;
    entry.gradient = jacobian;
    entry.theta = theta;
    entry.evaluation = e;
    entry.residuals = r;
    entry.jacobian = J;
    journal(std::move(entry));
  }
  return e;
}

void TuningRun::journal(JournalEntry entry) {
  entry.time_up = time_up_;
  entry.elapsed_s = history_.back().wall_s;
  entry.stage_elapsed_s = stage_elapsed_s();
  control_.journal->append(entry);
}

void TuningRun::record(const std::vector<double>& theta, const Evaluation& e, bool gradient,
                       const JournalEntry* replayed) {
  HistoryRow row;
  row.evaluation = static_cast<long>(history_.size()) + 1;
  row.stage = stage_;
  row.gradient = gradient;
  row.theta = theta;
  row.terms = e.terms;
  row.cost = e.cost;
  row.crashed = e.crashed;
  if (replayed) {
    // The earlier run's clocks: its time budgets decided as they did, and go on from there.
    const auto now = std::chrono::steady_clock::now();
    start_ = now - std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                       std::chrono::duration<double>(replayed->elapsed_s));
    stage_start_ = now - std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                             std::chrono::duration<double>(replayed->stage_elapsed_s));
    ++replayed_;
  }
  row.wall_s = replayed ? replayed->elapsed_s : elapsed_s();
  // Ties keep the earlier point: the result does not depend on timing.
  if (e.cost < best_cost_) {
    best_cost_ = e.cost;
    best_theta_ = theta;
    best_ = e;
  }
  ++stage_evaluations_;
  if (replayed) {
    time_up_ = replayed->time_up;  // no exchange between processes: --resume runs alone
  } else if (stage_spec_) {
    time_up_ = agreed_by_rank_zero(cost_.group(), stage_elapsed_s() >= stage_spec_->max_time_s);
  }
  if (control_.interrupt) {
    const int signal = control_.interrupt->load();
    interrupted_ = agreed_by_rank_zero(cost_.group(), signal != 0) ? (signal != 0 ? signal : 2) : 0;
  }
  history_.push_back(row);
  if (replayed && control_.journal) control_.journal->append(*replayed);
  if (progress_ && stage_spec_) progress_->evaluated(row, best_cost_, *stage_spec_, stage_evaluations_, stage_elapsed_s());
}

TuningResult run_pipeline(const TuningCost& cost, const std::vector<StageSpec>& stages, std::uint64_t seed,
                          ProgressSink* progress, const PipelineControl& control) {
  TuningRun run(cost, progress, control);
  TuningResult result;
  result.start_theta = cost.start();
  StageSpec start_stage;
  start_stage.kind = OptimizerKind::nlopt;
  start_stage.algorithm = "start";
  start_stage.max_evaluations = 1;
  run.begin_stage(0, start_stage);
  result.start = run.evaluate(result.start_theta, false);
  for (std::size_t i = 0; i < stages.size(); ++i) {
    if (run.interrupted()) {  // the stages a signal kept from running: none of their evaluations
      StageResult r;
      r.optimizer = stages[i].describe();
      r.best_cost = run.best_cost();
      r.stop_reason = kNotRun;
      result.stages.push_back(r);
      continue;
    }
    run.begin_stage(static_cast<int>(i) + 1, stages[i]);
    StageResult r = stages[i].kind == OptimizerKind::nlopt ? run_nlopt_stage(run, stages[i], seed + i)
                                                           : run_ceres_stage(run, stages[i]);
    r.evaluations = run.stage_evaluations();
    r.best_cost = run.best_cost();
    r.wall_s = run.stage_elapsed_s();
    result.stages.push_back(r);
  }
  if (progress) progress->finished();
  result.best_theta = run.best_theta();
  result.best = run.best();
  result.history = run.history();
  result.wall_s = run.elapsed_s();
  result.interrupted = run.interrupted();
  result.replayed = run.replayed();
  return result;
}

}  // namespace quadtune
