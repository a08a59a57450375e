// quadtune compare (issue 11, "the paper's Table 1 measured fairly"): tunes each controller of a
// problem's comparison (the problem's own controller from its gain_set and tuning section, the
// others from the "comparison" section) with the same pipeline, training scenarios, cost and
// budget, validates each tuned gain set on the same scenarios with validate's machinery
// (sim/monte_carlo, sim/requirements) and writes, under --out: comparison.json, comparison.md,
// comparison.csv, error_distributions.png, flights.png and <controller>/{gains.json, report.json,
// history.csv}. Every input is loaded and checked before anything is tuned or written: bad input
// exits 2 and writes nothing. The output directory is checked first and replaced whole
// (io/output_files.hpp); SIGINT/SIGTERM stops the run, writes nothing and exits 130/143. The
// work is quadtune/workflow/compare.hpp's; the command parses the options, calls it and prints.
#include <algorithm>
#include <iostream>
#include <thread>

#include "cli/commands.hpp"
#include "cli/tool_identity.hpp"
#include "cli/interrupt.hpp"
#include "cli/progress.hpp"
#include "quadtune/io/output_files.hpp"
#include "quadtune/workflow/compare.hpp"

namespace quadtune::cli {
namespace {

struct CompareOptions {
  CompareRequest request;
  std::string out_dir;
  bool figures = true, quiet = false, force = false;
};

void print_compared(const ControllerComparison& c, double window_start_s) {
  std::cerr << "quadtune compare: " << c.controller << ": cost " << c.cost_start << " -> " << c.cost_best << " in "
            << c.evaluations << " evaluations (budget " << c.budget_nlopt_evaluations << " + "
            << c.budget_ceres_iterations << " Ceres iterations), " << c.tune_wall_s << " s; tracking error "
            << c.whole.tracking_mean << " (whole) " << c.window.tracking_mean << " (t >= " << window_start_s
            << " s), pass rate " << c.pass_rate << "\n";
}

int run_compare(const CompareOptions& o) {
  // Every input loaded and checked first (workflow/compare.hpp), then the output directory.
  const ComparisonPlan plan = plan_comparison(o.request);
  const Problem& problem = plan.tunable.problem;
  const std::string out = o.out_dir.empty() ? "results/compare_" + problem.name : o.out_dir;
  OutputDirectory::check(out, o.force, "--out");
  const int threads =
      o.request.threads > 0 ? o.request.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  if (!plan.spec.normalisers && !o.quiet)
    std::cerr << "quadtune compare: warning: " << problem.file
              << ": /tuning/cost/normalisers: absent: each controller is normalised by its own starting flights, so "
                 "equal weights mean different trade-offs (docs/cost.md §3)\n";

  ComparisonRun run = comparison_run(plan, tool_description());
  OutputDirectory staging(out, o.force, "--out");
  std::vector<ErrorTrace> traces;
  for (const ComparedEntrant& entrant : plan.entrants) {
    if (!o.quiet) std::cerr << "quadtune compare: tuning " << entrant.name << " (" << entrant.space.size() << " gains)\n";
    StderrProgress progress(o.quiet);
    ErrorTrace trace;
    ControllerComparison c = compare_controller(plan, entrant, run, staging.path(),
                                                {threads, &progress, &g_interrupt, tool_identity()},
                                                o.figures ? &trace : nullptr);
    if (o.figures) traces.push_back(std::move(trace));
    if (!o.quiet) print_compared(c, run.window_start_s);
    run.controllers.push_back(std::move(c));
  }
  write_comparison(run, traces, staging.path(), o.figures, &g_interrupt);
  staging.commit();
  if (!o.quiet) std::cout << comparison_markdown(run) << "wrote " << out << "\n";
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
  CompareRequest& r = o->request;
  cmd->add_option("--problem", r.problem_file, "Problem file with tuning and comparison sections")->required();
  cmd->add_option("--controllers", r.controllers, "Comma-separated controllers (default: all the problem names)");
  cmd->add_option("--set", r.set_file, "Disturbance set to validate on (default: the problem's validation section)");
  auto* count = cmd->add_option("--count", r.count, "Validate on the first N scenarios only")->check(whole_number());
  cmd->add_option("--threads", r.threads, "Threads (tuning and validation)")->check(whole_number_in(1, 256));
  cmd->add_option("--seed", r.seed, "Seed of every controller's optimizers instead of the problem's")
      ->check(whole_number_in(0L, 1L << 53));
  auto* evaluations = cmd->add_option("--max-evaluations", r.max_evaluations,
                                      "Evaluation budget of each NLopt stage, for every controller [1, 1e7]")
                          ->check(whole_number());
  cmd->add_option("--out", o->out_dir, "Output directory (default results/compare_<problem>)")->check(non_empty_path());
  cmd->add_flag("--force", o->force, "Replace an existing, non-empty output directory (the whole of it)");
  cmd->add_flag("!--no-figures", o->figures, "Do not draw figures");
  cmd->add_flag("--quiet", o->quiet, "Print nothing on success");
  cmd->callback([&run, o, count, evaluations] {
    o->request.has_count = count->count() > 0;
    o->request.has_max_evaluations = evaluations->count() > 0;
    run = [o] { return run_compare_interruptible(*o); };
  });
}

}  // namespace quadtune::cli
