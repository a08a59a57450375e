#include "quadtune/workflow/robust.hpp"

#include <algorithm>
#include <chrono>

#include "quadtune/core/strict_json.hpp"
#include "quadtune/io/requirements_file.hpp"
#include "quadtune/io/scenario_json.hpp"
#include "quadtune/sim/monte_carlo.hpp"
#include "quadtune/workflow/interruption.hpp"

namespace quadtune {
namespace {

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

const SingleProcess kThisProcessAlone;

// The round's tuning from problem.gain_set on spec's training scenarios; the first round's cost
// normalisers are held in spec for the rounds after it.
void tune_round(const Problem& problem, TuningSpec& spec, const ToolIdentity& tool, int threads,
                const ProcessGroup& group, ProgressSink* progress, const std::atomic<int>* interrupt,
                RobustRound& round, TuningResult& result) {
  const auto t0 = std::chrono::steady_clock::now();
  const TuningCost cost(problem, spec, threads, &group);
  PipelineControl control;
  control.interrupt = interrupt;
  result = run_pipeline(cost, spec.stages, spec.seed, progress, control);
  if (result.interrupted) throw Interrupted(result.interrupted);
  round.training_scenarios = cost.scenario_count();
  round.cost_start = result.start.cost;
  round.cost_best = result.best.cost;
  round.evaluations = static_cast<long>(result.history.size());
  round.gains = tuned_gain_set(problem, spec, cost, result, tool);
  round.tune_wall_s = seconds_since(t0);
  if (!spec.normalisers) spec.normalisers = cost.context().normalisers;
}

// The round's check on its own held-out draws, judged as `validate` judges.
std::vector<ScenarioOutcome> check_round(const RobustPlan& plan, const RobustOptions& options, const Problem& problem,
                                         int threads, const ProcessGroup& group, const std::atomic<int>* interrupt,
                                         RobustRound& round) {
  const auto t0 = std::chrono::steady_clock::now();
  round.check_first = (round.round - 1) * options.check_count;
  round.check_count = options.check_count;
  const HeldOutDraws draws(plan.set, DrawPool::check, round.check_first, round.check_count);
  std::vector<ScenarioOutcome> outcomes = fly_on_every_process(problem, round.gains, draws, draws.size(), threads, group, interrupt);
  // A round's check (a few dozen draws) is judged on metrics and crashes; the evidence the
  // requirements ask for is the final verdict's, on the set's own scenarios.
  round.check = judge(outcomes, without_evidence(plan.requirements), problem.mode, problem.timing.duration_s);
  round.worst_score = severity_score(plan.requirements, outcomes[static_cast<std::size_t>(round.check.worst_scenario)].metrics,
                                     problem.timing.duration_s);
  round.check_wall_s = seconds_since(t0);
  return outcomes;
}

// The draws a failed check adds: every crashed one (in index order), then the worst of the rest
// by severity score (ties: the lower index), at most max_added in all.
std::vector<int> draws_to_add(const std::vector<ScenarioOutcome>& outcomes, const RobustPlan& plan,
                              const RobustOptions& options, double duration_s, int first) {
  std::vector<int> crashed, rest;
  for (std::size_t k = 0; k < outcomes.size(); ++k)
    (outcomes[k].metrics.crashed ? crashed : rest).push_back(static_cast<int>(k));
  std::vector<double> score(outcomes.size());
  for (int k : rest) score[static_cast<std::size_t>(k)] = severity_score(plan.requirements, outcomes[static_cast<std::size_t>(k)].metrics, duration_s);
  std::stable_sort(rest.begin(), rest.end(), [&](int a, int b) { return score[static_cast<std::size_t>(a)] < score[static_cast<std::size_t>(b)]; });
  std::vector<int> added;
  for (int k : crashed)
    if (static_cast<int>(added.size()) < options.max_added) added.push_back(first + k);
  for (int i = 0; i < options.add_worst && i < static_cast<int>(rest.size()); ++i)
    if (static_cast<int>(added.size()) < options.max_added) added.push_back(first + rest[static_cast<std::size_t>(i)]);
  return added;
}

// Round a is better than round b: its check passed where b's did not, fewer crashes, then a
// higher worst score.
bool better(const RobustRound& a, const RobustRound& b) {
  if (a.check.passed() != b.check.passed()) return a.check.passed();
  if (a.check.crashed != b.check.crashed) return a.check.crashed < b.check.crashed;
  return a.worst_score > b.worst_score;
}

// A round as robust.json holds it: no wall times, so that the same inputs give the same bytes.
nlohmann::ordered_json round_json(const RobustRound& r) {
  nlohmann::ordered_json j;
  j["round"] = r.round;
  j["training_scenarios"] = r.training_scenarios;
  j["cost_start"] = r.cost_start;
  j["cost_best"] = r.cost_best;
  j["evaluations"] = r.evaluations;
  j["check"] = {{"pool", "check"}, {"first_draw", r.check_first}, {"count", r.check_count},
                {"crashed", r.check.crashed}, {"verdict", r.check.passed() ? "PASS" : "FAIL"},
                {"worst_draw", r.check_first + r.check.worst_scenario}, {"worst_score", r.worst_score}};
  j["check"]["requirements"] = nlohmann::ordered_json::array();
  for (const RequirementResult& q : r.check.requirements) j["check"]["requirements"].push_back(requirement_json(q));
  j["added_draws"] = r.added;
  return j;
}

}  // namespace

std::vector<ScenarioOutcome> fly_on_every_process(const Problem& problem, const GainSet& gains,
                                                  const ScenarioSource& source, int count, int threads,
                                                  const ProcessGroup& group, const std::atomic<int>* interrupt) {
  const auto describe = [](const Scenario& s) { return scenario_to_json(s); };
  const auto stop = [interrupt](int, int) { throw_if_interrupted(interrupt); };
  if (group.size() == 1) return fly_scenarios(problem, gains, source, 0, count, threads, describe, stop);
  const auto [first, last] = shard_range(group.rank() + 1, group.size(), count);
  const ValidationInputs inputs = {{"count", count}};
  const std::vector<ScenarioOutcome> mine = fly_scenarios(problem, gains, source, first, last, threads, describe, stop);
  const std::vector<std::string> parts = group.all_gather(shard_json(inputs, group.rank() + 1, group.size(), mine));
  std::vector<Shard> shards;
  for (std::size_t r = 0; r < parts.size(); ++r) shards.push_back(shard_from_text(parts[r], "MPI rank " + std::to_string(r)));
  return merge_shards(shards);
}

RobustPlan plan_robust(const std::string& problem_file, const std::string& set_file,
                       const std::string& requirements_file) {
  RobustPlan plan;
  plan.tunable = load_tunable_problem(problem_file);
  const Problem& p = plan.tunable.problem;
  std::string set = set_file;
  if (set.empty()) {
    const std::optional<TrainingSet>& training = plan.tunable.tuning.training_set;
    if (!training || training->sets.size() != 1)
      throw InputError("--set: " + p.file + ": /tuning/training_scenarios names no single disturbance set to check "
                       "the rounds on; give --set FILE");
    set = training->sets.front().file;
  }
  plan.set = load_disturbance_set(set);
  if (plan.set.generator_count() == 0)
    throw InputError("--set: " + plan.set.file + " has no monte_carlo entry to draw the rounds' held-out checks from");
  if (!requirements_file.empty()) {
    plan.requirements = load_requirements_file(requirements_file, p.mode).requirements;
  } else {
    if (!p.validation)
      throw InputError(p.file + ": /validation: the problem states no requirements; give --requirements FILE");
    plan.requirements = p.validation->requirements;
  }
  return plan;
}

RobustOutcome run_robust(const RobustPlan& plan, const RobustOptions& options, const ToolIdentity& tool, int threads,
                         const ProcessGroup* group, ProgressSink* progress, RoundSink* rounds,
                         const std::atomic<int>* interrupt) {
  const ProcessGroup& processes = group ? *group : kThisProcessAlone;
  TuningSpec spec = plan.tunable.tuning;
  if (!spec.training_set) spec.training_set = TrainingSet{{}, spec.training_scenarios()};
  Problem problem = plan.tunable.problem;
  RobustOutcome out;
  for (int r = 1; r <= options.rounds; ++r) {
    RobustRound round;
    round.round = r;
    TuningResult result;
    const TuningSpec tuned_on = spec;  // before this round's normalisers are held
    tune_round(problem, spec, tool, threads, processes, progress, interrupt, round, result);
    const std::vector<ScenarioOutcome> outcomes = check_round(plan, options, problem, threads, processes, interrupt, round);
    const bool last = r == options.rounds || round.check.passed();
    if (!last) round.added = draws_to_add(outcomes, plan, options, problem.timing.duration_s, round.check_first);
    out.rounds.push_back(round);
    if (out.rounds.size() == 1 || better(round, out.rounds[static_cast<std::size_t>(out.chosen)])) {
      out.chosen = static_cast<int>(out.rounds.size()) - 1;
      out.spec = tuned_on;
      out.result = result;
    }
    if (rounds) rounds->round_done(out.rounds.back(), options);
    if (last) break;
    for (int draw : round.added) spec.training_set->scenarios.push_back(plan.set.draw_held_out(DrawPool::check, draw).scenario);
    problem.gain_set = out.rounds[static_cast<std::size_t>(out.chosen)].gains;  // re-tune from the best so far
  }
  out.gains = out.rounds[static_cast<std::size_t>(out.chosen)].gains;
  return out;
}

nlohmann::ordered_json robust_json(const RobustPlan& plan, const RobustOptions& options, const RobustOutcome& outcome) {
  nlohmann::ordered_json j;
  j["format"] = "quadtune.robust";
  j["version"] = 1;
  j["problem"] = {{"file", plan.tunable.problem.file}, {"sha256", plan.tunable.problem.sha256}};
  j["set"] = {{"file", plan.set.file}, {"sha256", plan.set.sha256}, {"name", plan.set.name}};
  j["options"] = {{"rounds", options.rounds},
                  {"check_count", options.check_count},
                  {"add_worst", options.add_worst},
                  {"max_added", options.max_added}};
  j["rounds"] = nlohmann::ordered_json::array();
  for (const RobustRound& r : outcome.rounds) j["rounds"].push_back(round_json(r));
  const RobustRound& chosen = outcome.rounds[static_cast<std::size_t>(outcome.chosen)];
  j["chosen_round"] = chosen.round;
  j["passed_a_check"] = chosen.check.passed();
  return j;
}

}  // namespace quadtune
