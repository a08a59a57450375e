#include "quadtune/workflow/compare.hpp"

#include <algorithm>
#include <chrono>
#include <limits>
#include <sstream>
#include <tuple>

#include "quadtune/core/strict_json.hpp"
#include "quadtune/io/csv.hpp"
#include "quadtune/io/disturbance_set.hpp"
#include "quadtune/io/output_files.hpp"
#include "quadtune/io/scenario_json.hpp"
#include "quadtune/runtime/gain_set_file.hpp"
#include "quadtune/sim/parallel_for.hpp"
#include "quadtune/sim/simulation.hpp"
#include "quadtune/tune/tuning_record.hpp"
#include "quadtune/workflow/interruption.hpp"

namespace quadtune {
namespace {

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// The pipeline's budget: the NLopt stages' evaluations and the Ceres stages' iterations.
std::pair<long, long> stage_budget(const std::vector<StageSpec>& stages) {
  long evaluations = 0, iterations = 0;
  for (const StageSpec& s : stages) {
    if (s.kind == OptimizerKind::nlopt) evaluations += s.max_evaluations;  // over all its starts
    else iterations += s.max_iterations;
  }
  return {evaluations, iterations};
}

nlohmann::ordered_json stages_json(const std::vector<StageSpec>& stages) {
  nlohmann::ordered_json a = nlohmann::ordered_json::array();
  for (const StageSpec& s : stages) {
    nlohmann::ordered_json o;
    o["stage"] = s.describe();
    if (s.kind == OptimizerKind::nlopt) o["max_evaluations"] = s.max_evaluations;
    else o["max_iterations"] = s.max_iterations;
    o["max_time_s"] = s.max_time_s;
    a.push_back(o);
  }
  return a;
}

// The problem's tuning with the request's seed and NLopt budget, each stage checked by the file's
// own rules (StageSpec::validate).
TuningSpec overridden_spec(const TunableProblem& tunable, const CompareRequest& r) {
  TuningSpec spec = tunable.tuning;
  if (r.seed >= 0) spec.seed = static_cast<std::uint64_t>(r.seed);
  for (StageSpec& s : spec.stages) {
    if (r.has_max_evaluations && s.kind == OptimizerKind::nlopt) s.max_evaluations = r.max_evaluations;
    if (const RuleCheck broken = s.validate()) {
      if (broken->field == "max_evaluations") throw InputError("--max-evaluations: " + broken->message);
      throw InputError(tunable.problem.file + ": /tuning/optimizer/stages: " + broken->field + ": " + broken->message);
    }
  }
  return spec;
}

// The controllers named in `list` (comma-separated; empty: all of them), in the order named.
std::vector<ComparedEntrant> chosen_entrants(const TunableProblem& tunable, const TuningSpec& spec,
                                             const std::string& list) {
  const Problem& problem = tunable.problem;
  std::vector<ComparedEntrant> all;
  all.push_back({to_string(problem.gain_set.type), problem.gain_set_file, problem.gain_set, spec.space});
  for (const ComparedController& c : tunable.comparison->controllers)
    all.push_back({to_string(c.gain_set.type), c.gain_set_file, c.gain_set, c.space});
  if (list.empty()) return all;
  std::vector<ComparedEntrant> chosen;
  std::stringstream names(list);
  std::string name;
  while (std::getline(names, name, ',')) {
    auto it = std::find_if(all.begin(), all.end(), [&](const auto& e) { return e.name == name; });
    if (it == all.end()) {
      std::string known;
      for (const auto& e : all) known += (known.empty() ? "" : ", ") + e.name;
      throw InputError("--controllers: \"" + name + "\" is not in the comparison of " + problem.file + ": one of " + known);
    }
    if (std::any_of(chosen.begin(), chosen.end(), [&](const auto& e) { return e.name == name; }))
      throw InputError("--controllers: \"" + name + "\" is named twice");
    chosen.push_back(*it);
  }
  return chosen;
}

// The validation scenarios: the request's disturbance set, or the problem's validation section.
void choose_scenarios(ComparisonPlan& plan, const CompareRequest& r) {
  const Problem& problem = plan.tunable.problem;
  if (!r.set_file.empty()) {
    auto set = std::make_unique<DisturbanceSet>(load_disturbance_set(r.set_file));
    plan.scenarios = {{"kind", "disturbance_set"}, {"file", set->file}, {"sha256", set->sha256}, {"name", set->name}};
    plan.source = std::move(set);
  } else {
    plan.source = std::make_unique<ValidationSamples>(problem.name, problem.validation->scenario, problem.validation->count);
    plan.scenarios = {{"kind", "problem_validation"}, {"file", problem.file}, {"sha256", problem.sha256}};
  }
  plan.count = plan.source->size();
  if (r.has_count) {
    if (r.count < 1 || r.count > plan.source->size())
      throw InputError("--count: value " + std::to_string(r.count) + " is out of range: the scenarios hold 1.." +
                       std::to_string(plan.source->size()));
    plan.count = static_cast<int>(r.count);
  }
  plan.scenarios["count"] = plan.count;
}

// Tunes the entrant (the problem with its starting gains and search space; all else shared),
// writes its files under out_dir/<name>/ and returns the gain set read back from gains.json.
GainSet tune_entrant(const ComparisonPlan& plan, const ComparedEntrant& entrant, const std::string& out_dir,
                     const CompareControl& control, ControllerComparison& c) {
  Problem p = plan.tunable.problem;
  p.gain_set = entrant.start;
  p.gain_set_file = entrant.file;
  TuningSpec s = plan.spec;
  s.space = entrant.space;
  c.controller = entrant.name;
  c.start_gain_set = entrant.file;
  c.gains_searched = s.space.size();
  std::tie(c.budget_nlopt_evaluations, c.budget_ceres_iterations) = stage_budget(s.stages);
  const auto t0 = std::chrono::steady_clock::now();
  TuningCost cost(p, s, s.threads);
  PipelineControl pipeline;
  pipeline.interrupt = control.interrupt;
  const TuningResult result = run_pipeline(cost, s.stages, s.seed, control.progress, pipeline);
  if (result.interrupted) throw Interrupted(result.interrupted);
  c.tune_wall_s = seconds_since(t0);
  c.evaluations = static_cast<long>(result.history.size());
  for (const StageResult& st : result.stages) c.stage_evaluations.push_back(st.evaluations);
  c.cost_start = result.start.cost;
  c.cost_best = result.best.cost;
  c.at_bounds = gains_at_bounds(cost.space(), result.best_theta);
  const GainSet tuned_in_memory = tuned_gain_set(p, s, cost, result, control.tool);
  const std::string dir = out_dir + "/" + entrant.name;
  ensure_directory(dir);
  const std::string text = gain_set_to_string(tuned_in_memory);
  write_file_atomically(dir + "/gains.json", text);
  write_file_atomically(dir + "/report.json", tuning_report(p, s, cost, result).dump(2) + "\n");
  write_file_atomically(dir + "/history.csv", csv_text(history_columns(cost.space()), history_rows(result, cost.space())));
  c.tuned_gain_set = entrant.name + "/gains.json";
  return read_gain_set(parse_json_text(text, dir + "/gains.json"), dir + "/gains.json");
}

// The window and the effort above feedforward need each flight's record: every scenario flown
// again, read whole and from the window's start.
void read_again(const ComparisonPlan& plan, const GainSet& tuned, double window_start_s, int threads,
                ControllerComparison& c) {
  const Problem& problem = plan.tunable.problem;
  const auto count = static_cast<std::size_t>(plan.count);
  std::vector<FlightMetrics> whole(count), window(count);
  std::vector<Eigen::Vector4d> ff_whole(count), ff_window(count);
  parallel_for(plan.count, threads, [&](int k) {
    const SimulationResult r = simulate_flight(problem, tuned, plan.source->draw(k).scenario);
    const auto i = static_cast<std::size_t>(k);
    const double hover = tuned.nominal.weight_N();
    whole[i] = c.outcomes[i].metrics;
    window[i] = compute_metrics_from(r.record, hover, window_start_s);
    ff_whole[i] = effort_above_feedforward_rms(r.record, tuned.nominal.nominal_c(), tuned.nominal.gravity_mps2,
                                               -std::numeric_limits<double>::infinity());
    ff_window[i] = effort_above_feedforward_rms(r.record, tuned.nominal.nominal_c(), tuned.nominal.gravity_mps2,
                                                window_start_s);
  });
  c.whole = reading_of(whole, ff_whole, problem.mode, &c.tracking_whole);
  c.window = reading_of(window, ff_window, problem.mode, &c.tracking_window);
}

// Validates the tuned gain set as quadtune validate would, and reads its flights again.
void validate_entrant(const ComparisonPlan& plan, const ComparisonRun& run, const GainSet& tuned, int threads,
                      ControllerComparison& c) {
  const Problem& problem = plan.tunable.problem;
  const auto t1 = std::chrono::steady_clock::now();
  c.outcomes = fly_scenarios(problem, tuned, *plan.source, 0, plan.count, threads,
                             [](const Scenario& sc) { return scenario_to_json(sc); });
  c.verdict = judge(c.outcomes, run.requirements, problem.mode, problem.timing.duration_s);
  read_again(plan, tuned, run.window_start_s, threads, c);
  int passed = 0;
  for (const ScenarioOutcome& sc : c.outcomes) {
    if (sc.metrics.crashed) ++c.crashed;
    else if (tightest_margin(run.requirements, sc.metrics) >= 0.0) ++passed;
  }
  c.pass_rate = static_cast<double>(passed) / plan.count;
  c.validate_wall_s = seconds_since(t1);
}

}  // namespace

ComparisonPlan plan_comparison(const CompareRequest& request) {
  ComparisonPlan plan;
  plan.tunable = load_tunable_problem(request.problem_file);
  const Problem& problem = plan.tunable.problem;
  plan.spec = overridden_spec(plan.tunable, request);
  if (!plan.tunable.comparison)
    throw InputError(problem.file + ": /comparison: missing: the problem names no controllers to compare (docs/formats.md §2.8)");
  if (!problem.validation)
    throw InputError(problem.file + ": /validation: missing: the comparison judges the problem's validation requirements");
  if (request.threads > 0) plan.spec.threads = request.threads;
  plan.entrants = chosen_entrants(plan.tunable, plan.spec, request.controllers);
  choose_scenarios(plan, request);
  return plan;
}

ComparisonRun comparison_run(const ComparisonPlan& plan, const std::string& tool) {
  const Problem& problem = plan.tunable.problem;
  ComparisonRun run;
  run.tool = tool;
  run.problem_file = problem.file;
  run.problem_sha256 = problem.sha256;
  run.problem_name = problem.name;
  run.scenarios = plan.scenarios;
  run.count = plan.count;
  run.window_start_s = plan.tunable.comparison->window_start_s;
  run.mode = problem.mode;
  run.normalisers = plan.spec.normalisers ? "shared" : "own";
  run.stages = stages_json(plan.spec.stages);
  run.requirements = problem.validation->requirements;
  return run;
}

ControllerComparison compare_controller(const ComparisonPlan& plan, const ComparedEntrant& entrant,
                                        const ComparisonRun& run, const std::string& out_dir,
                                        const CompareControl& control, ErrorTrace* trace) {
  ControllerComparison c;
  const GainSet tuned = tune_entrant(plan, entrant, out_dir, control, c);
  validate_entrant(plan, run, tuned, control.threads, c);
  if (trace != nullptr) {
    const Problem& problem = plan.tunable.problem;
    *trace = error_trace(simulate_flight(problem, tuned, Scenario::realise(problem.scenario)).record, 10);
  }
  return c;
}

void write_comparison(const ComparisonRun& run, const std::vector<ErrorTrace>& traces, const std::string& out_dir,
                      bool figures, const std::atomic<int>* interrupt) {
  write_file_atomically(out_dir + "/comparison.csv", comparison_csv(run));
  write_file_atomically(out_dir + "/comparison.md", comparison_markdown(run));
  if (figures) write_comparison_figures(run, traces, out_dir, run.problem_name);
  throw_if_interrupted(interrupt);
  write_file_atomically(out_dir + "/comparison.json", comparison_json(run));  // last: present means complete
}

}  // namespace quadtune
