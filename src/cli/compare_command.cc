// quadtune compare (issue 11, "the paper's Table 1 measured fairly"): tunes each controller of a
// problem's comparison (the problem's own controller from its gain_set and tuning section, the
// others from the "comparison" section) with the same pipeline, training scenarios, cost and
// budget, validates each tuned gain set on the same scenarios with validate's machinery
// (sim/monte_carlo, sim/requirements) and writes, under --out: comparison.json, comparison.md,
// comparison.csv, error_distributions.png, flights.png and <controller>/{gains.json, report.json,
// history.csv}. Every input is loaded and checked before anything is tuned or written: bad input
// exits 2 and writes nothing. The output directory is checked first and replaced whole
// (io/output_files.hpp); SIGINT/SIGTERM stops the run, writes nothing and exits 130/143.
#include <chrono>
#include <iostream>
#include <sstream>
#include <thread>
#include <tuple>

#include "cli/commands.hpp"
#include "cli/tool_identity.hpp"
#include "cli/interrupt.hpp"
#include "cli/progress.hpp"
#include "quadtune/core/strict_json.hpp"
#include "quadtune/io/csv.hpp"
#include "quadtune/io/disturbance_set.hpp"
#include "quadtune/io/output_files.hpp"
#include "quadtune/io/problem_file.hpp"
#include "quadtune/io/scenario_json.hpp"
#include "quadtune/io/sha256.hpp"
#include "quadtune/report/comparison.hpp"
#include "quadtune/runtime/gain_set_file.hpp"
#include "quadtune/sim/parallel_for.hpp"
#include "quadtune/sim/simulation.hpp"
#include "quadtune/tune/tuner.hpp"
#include "quadtune/tune/tuning_record.hpp"

namespace quadtune::cli {
namespace {

struct CompareOptions {
  std::string problem_file, controllers, set_file, out_dir;
  long count = 0, seed = -1, max_evaluations = -1;
  int threads = 0;
  bool figures = true, quiet = false, force = false, has_count = false, has_max_evaluations = false;
};

// One controller to tune: its starting gain set and search space.
struct Entrant {
  std::string file;
  GainSet start;
  SearchSpace space;
};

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

int run_compare(const CompareOptions& o) {
  // ---- load and check everything first ----
  TunableProblem tunable = load_tunable_problem(o.problem_file);
  const Problem& problem = tunable.problem;
  TuningSpec spec = tunable.tuning;
  // The same overrides for every controller, so the budget stays equal.
  if (o.seed >= 0) spec.seed = static_cast<std::uint64_t>(o.seed);
  for (StageSpec& s : spec.stages) {
    if (o.has_max_evaluations && s.kind == OptimizerKind::nlopt) s.max_evaluations = o.max_evaluations;
    if (const RuleCheck broken = s.validate()) {
      if (broken->field == "max_evaluations") throw InputError("--max-evaluations: " + broken->message);
      throw InputError(problem.file + ": /tuning/optimizer/stages: " + broken->field + ": " + broken->message);
    }
  }
  if (!tunable.comparison)
    throw InputError(problem.file + ": /comparison: missing: the problem names no controllers to compare (docs/formats.md §2.8)");
  if (!problem.validation)
    throw InputError(problem.file + ": /validation: missing: the comparison judges the problem's validation requirements");
  if (o.threads > 0) spec.threads = o.threads;
  std::vector<std::pair<std::string, Entrant>> all;
  all.push_back({to_string(problem.gain_set.type), {problem.gain_set_file, problem.gain_set, spec.space}});
  for (const ComparedController& c : tunable.comparison->controllers)
    all.push_back({to_string(c.gain_set.type), {c.gain_set_file, c.gain_set, c.space}});
  std::vector<std::pair<std::string, Entrant>> chosen;
  if (o.controllers.empty()) {
    chosen = all;
  } else {
    std::stringstream list(o.controllers);
    std::string name;
    while (std::getline(list, name, ',')) {
      auto it = std::find_if(all.begin(), all.end(), [&](const auto& e) { return e.first == name; });
      if (it == all.end()) {
        std::string known;
        for (const auto& e : all) known += (known.empty() ? "" : ", ") + e.first;
        throw InputError("--controllers: \"" + name + "\" is not in the comparison of " + problem.file + ": one of " + known);
      }
      if (std::any_of(chosen.begin(), chosen.end(), [&](const auto& e) { return e.first == name; }))
        throw InputError("--controllers: \"" + name + "\" is named twice");
      chosen.push_back(*it);
    }
  }
  std::unique_ptr<ScenarioSource> source;
  nlohmann::ordered_json scenarios;
  if (!o.set_file.empty()) {
    auto set = std::make_unique<DisturbanceSet>(load_disturbance_set(o.set_file));
    scenarios = {{"kind", "disturbance_set"}, {"file", set->file}, {"sha256", set->sha256}, {"name", set->name}};
    source = std::move(set);
  } else {
    source = std::make_unique<ValidationSamples>(problem.name, problem.validation->scenario, problem.validation->count);
    scenarios = {{"kind", "problem_validation"}, {"file", problem.file}, {"sha256", problem.sha256}};
  }
  int count = source->size();
  if (o.has_count) {
    if (o.count < 1 || o.count > source->size())
      throw InputError("--count: value " + std::to_string(o.count) + " is out of range: the scenarios hold 1.." +
                       std::to_string(source->size()));
    count = static_cast<int>(o.count);
  }
  scenarios["count"] = count;
  const std::string out = o.out_dir.empty() ? "results/compare_" + problem.name : o.out_dir;
  OutputDirectory::check(out, o.force, "--out");
  const int threads = o.threads > 0 ? o.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  if (!spec.normalisers && !o.quiet)
    std::cerr << "quadtune compare: warning: " << problem.file
              << ": /tuning/cost/normalisers: absent: each controller is normalised by its own starting flights, so "
                 "equal weights mean different trade-offs (docs/cost.md §3)\n";

  ComparisonRun run;
  run.tool = tool_description();
  run.problem_file = problem.file;
  run.problem_sha256 = problem.sha256;
  run.problem_name = problem.name;
  run.scenarios = scenarios;
  run.count = count;
  run.window_start_s = tunable.comparison->window_start_s;
  run.mode = problem.mode;
  run.normalisers = spec.normalisers ? "shared" : "own";
  run.stages = stages_json(spec.stages);
  run.requirements = problem.validation->requirements;

  OutputDirectory staging(out, o.force, "--out");
  const std::string target = out;
  const std::string& dir_out = staging.path();
  std::vector<ErrorTrace> traces;
  const Scenario own_scenario = Scenario::realise(problem.scenario);
  for (const auto& [name, entrant] : chosen) {
    // The problem with this controller's starting gains and search space; all else shared.
    Problem p = problem;
    p.gain_set = entrant.start;
    p.gain_set_file = entrant.file;
    TuningSpec s = spec;
    s.space = entrant.space;
    ControllerComparison c;
    c.controller = name;
    c.start_gain_set = entrant.file;
    c.gains_searched = s.space.size();
    std::tie(c.budget_nlopt_evaluations, c.budget_ceres_iterations) = stage_budget(s.stages);
    if (!o.quiet) std::cerr << "quadtune compare: tuning " << name << " (" << c.gains_searched << " gains)\n";
    const auto t0 = std::chrono::steady_clock::now();
    TuningCost cost(p, s, s.threads);
    StderrProgress progress(o.quiet);
    PipelineControl control;
    control.interrupt = &g_interrupt;
    const TuningResult result = run_pipeline(cost, s.stages, s.seed, &progress, control);
    if (result.interrupted) throw Interrupted(result.interrupted);
    c.tune_wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    c.evaluations = static_cast<long>(result.history.size());
    for (const StageResult& st : result.stages) c.stage_evaluations.push_back(st.evaluations);
    c.cost_start = result.start.cost;
    c.cost_best = result.best.cost;
    c.at_bounds = gains_at_bounds(cost.space(), result.best_theta);
    const GainSet tuned_in_memory = tuned_gain_set(p, s, cost, result, tool_identity());
    const std::string dir = dir_out + "/" + name;
    ensure_directory(dir);
    const std::string text = gain_set_to_string(tuned_in_memory);
    write_file_atomically(dir + "/gains.json", text);
    write_file_atomically(dir + "/report.json", tuning_report(p, s, cost, result).dump(2) + "\n");
    write_file_atomically(dir + "/history.csv", csv_text(history_columns(cost.space()), history_rows(result, cost.space())));
    c.tuned_gain_set = name + "/gains.json";
    // Validated as quadtune validate --gains would: the gain set read back from its file.
    const GainSet tuned = read_gain_set(parse_json_text(text, dir + "/gains.json"), dir + "/gains.json");
    const auto t1 = std::chrono::steady_clock::now();
    c.outcomes = fly_scenarios(problem, tuned, *source, 0, count, threads,
                               [](const Scenario& sc) { return scenario_to_json(sc); });
    c.verdict = judge(c.outcomes, run.requirements, problem.mode, problem.timing.duration_s);
    // The window and the effort above feedforward need each flight's record: flown again.
    std::vector<FlightMetrics> whole(static_cast<std::size_t>(count)), window(static_cast<std::size_t>(count));
    std::vector<Eigen::Vector4d> ff_whole(static_cast<std::size_t>(count)), ff_window(static_cast<std::size_t>(count));
    parallel_for(count, threads, [&](int k) {
      const SimulationResult r = simulate_flight(problem, tuned, source->draw(k).scenario);
      const auto i = static_cast<std::size_t>(k);
      const double hover = tuned.nominal.weight_N();
      whole[i] = c.outcomes[i].metrics;
      window[i] = compute_metrics_from(r.record, hover, run.window_start_s);
      ff_whole[i] = effort_above_feedforward_rms(r.record, tuned.nominal.nominal_c(), tuned.nominal.gravity_mps2,
                                                 -std::numeric_limits<double>::infinity());
      ff_window[i] = effort_above_feedforward_rms(r.record, tuned.nominal.nominal_c(), tuned.nominal.gravity_mps2,
                                                  run.window_start_s);
    });
    c.whole = reading_of(whole, ff_whole, problem.mode, &c.tracking_whole);
    c.window = reading_of(window, ff_window, problem.mode, &c.tracking_window);
    int passed = 0;
    for (const ScenarioOutcome& sc : c.outcomes) {
      if (sc.metrics.crashed) ++c.crashed;
      else if (tightest_margin(run.requirements, sc.metrics) >= 0.0) ++passed;
    }
    c.pass_rate = static_cast<double>(passed) / count;
    c.validate_wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
    if (o.figures) traces.push_back(error_trace(simulate_flight(problem, tuned, own_scenario).record, 10));
    if (!o.quiet)
      std::cerr << "quadtune compare: " << name << ": cost " << c.cost_start << " -> " << c.cost_best << " in "
                << c.evaluations << " evaluations (budget " << c.budget_nlopt_evaluations << " + "
                << c.budget_ceres_iterations << " Ceres iterations), " << c.tune_wall_s << " s; tracking error "
                << c.whole.tracking_mean << " (whole) " << c.window.tracking_mean << " (t >= " << run.window_start_s
                << " s), pass rate " << c.pass_rate << "\n";
    run.controllers.push_back(std::move(c));
  }
  write_file_atomically(dir_out + "/comparison.csv", comparison_csv(run));
  write_file_atomically(dir_out + "/comparison.md", comparison_markdown(run));
  if (o.figures) write_comparison_figures(run, traces, dir_out, problem.name);
  throw_if_interrupted();
  write_file_atomically(dir_out + "/comparison.json", comparison_json(run));  // last: present means complete
  staging.commit();
  if (!o.quiet) std::cout << comparison_markdown(run) << "wrote " << target << "\n";
  return 0;
}

// run_compare with the signal handler: a signal stops it, nothing is committed, 128 + signal.
int run_compare_interruptible(const CompareOptions& o) {
  InterruptHandler handler;
  try {
    return run_compare(o);
  } catch (const std::exception&) {
    const int signal = g_interrupt.load();
    if (signal == 0) throw;
    std::cerr << "quadtune compare: interrupted by signal " << signal << "; nothing written\n";
    return interrupted_status(signal);
  }
}

}  // namespace

void add_compare_command(CLI::App& app, Action& run) {
  auto o = std::make_shared<CompareOptions>();
  CLI::App* cmd = app.add_subcommand(
      "compare", "Tune every controller of a problem's comparison with the same budget and validate each on the same scenarios");
  cmd->add_option("--problem", o->problem_file, "Problem file with tuning and comparison sections")->required();
  cmd->add_option("--controllers", o->controllers, "Comma-separated controllers (default: all the problem names)");
  cmd->add_option("--set", o->set_file, "Disturbance set to validate on (default: the problem's validation section)");
  auto* count = cmd->add_option("--count", o->count, "Validate on the first N scenarios only");
  cmd->add_option("--threads", o->threads, "Threads (tuning and validation)")->check(whole_number_in(1, 256));
  cmd->add_option("--seed", o->seed, "Seed of every controller's optimizers instead of the problem's")
      ->check(whole_number_in(0L, 1L << 53));
  auto* evaluations = cmd->add_option("--max-evaluations", o->max_evaluations,
                                      "Evaluation budget of each NLopt stage, for every controller [1, 1e7]");
  cmd->add_option("--out", o->out_dir, "Output directory (default results/compare_<problem>)");
  cmd->add_flag("--force", o->force, "Replace an existing, non-empty output directory (the whole of it)");
  cmd->add_flag("!--no-figures", o->figures, "Do not draw figures");
  cmd->add_flag("--quiet", o->quiet, "Print nothing on success");
  cmd->callback([&run, o, count, evaluations] {
    o->has_count = count->count() > 0;
    o->has_max_evaluations = evaluations->count() > 0;
    run = [o] { return run_compare_interruptible(*o); };
  });
}

}  // namespace quadtune::cli
