#include "quadtune/tune/tuner.hpp"

namespace quadtune {

TuningRun::TuningRun(const TuningCost& cost, ProgressSink* progress)
    : cost_(cost), progress_(progress), start_(std::chrono::steady_clock::now()), stage_start_(start_) {}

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

Evaluation TuningRun::evaluate(const std::vector<double>& theta, bool gradient) {
  Evaluation e = cost_.evaluate(theta, gradient);
  record(theta, e, gradient);
  return e;
}

void TuningRun::record(const std::vector<double>& theta, const Evaluation& e, bool gradient) {
  HistoryRow row;
  row.evaluation = static_cast<long>(history_.size()) + 1;
  row.stage = stage_;
  row.gradient = gradient;
  row.theta = theta;
  row.terms = e.terms;
  row.cost = e.cost;
  row.crashed = e.crashed;
  row.wall_s = elapsed_s();
  // Ties keep the earlier point: the result does not depend on timing.
  if (e.cost < best_cost_) {
    best_cost_ = e.cost;
    best_theta_ = theta;
    best_ = e;
  }
  ++stage_evaluations_;
  if (stage_spec_) time_up_ = agreed_by_rank_zero(cost_.group(), stage_elapsed_s() >= stage_spec_->max_time_s);
  history_.push_back(row);
  if (progress_ && stage_spec_) progress_->evaluated(row, best_cost_, *stage_spec_, stage_evaluations_, stage_elapsed_s());
}

TuningResult run_pipeline(const TuningCost& cost, const std::vector<StageSpec>& stages, std::uint64_t seed,
                          ProgressSink* progress) {
  TuningRun run(cost, progress);
  TuningResult result;
  result.start_theta = cost.start();
  StageSpec start_stage;
  start_stage.kind = OptimizerKind::nlopt;
  start_stage.algorithm = "start";
  start_stage.max_evaluations = 1;
  run.begin_stage(0, start_stage);
  result.start = run.evaluate(result.start_theta, false);
  for (std::size_t i = 0; i < stages.size(); ++i) {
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
  return result;
}

}  // namespace quadtune
