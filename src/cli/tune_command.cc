// quadtune tune: searches a problem's gains with its optimizer pipeline and writes, under
// results/<problem>/: gains.json (the tuned gain set, the format the runtime consumes), history.csv
// (every evaluation), report.json, convergence.png and before/ and after/ flights with figures.
// Under `mpirun -n K` every rank runs the pipeline in lockstep on its share of the training
// scenarios (tune/process_group.hpp); rank 0 alone talks and writes, the same bytes as one process.
// The output directory is checked before any work and replaced whole (io/output_files.hpp);
// every evaluation goes to tuning_journal.bin (io/tuning_journal.hpp) as it is made. Ctrl-C or
// SIGTERM stops the search after the evaluation in flight: the best gain set so far is written,
// marked incomplete, and the exit status is 130 (143); --resume DIR replays the journal and goes on.
// The work is quadtune/workflow/tune.hpp's; the command parses the options, calls it and prints.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "cli/tool_identity.hpp"
#include "cli/mpi_world.hpp"
#include "cli/interrupt.hpp"
#include "cli/mpi_deadline.hpp"
#include "cli/progress.hpp"
#include "quadtune/core/strict_json.hpp"
#include "quadtune/io/output_files.hpp"
#include "quadtune/io/problem_file.hpp"
#include "quadtune/io/tuning_journal.hpp"
#include "quadtune/workflow/tune.hpp"

namespace quadtune::cli {
namespace {

struct TuneOptions {
  std::string problem_file, out_dir, resume_dir;
  TuneOverrides overrides;
  bool figures = true, quiet = false, force = false;
};

// The sensitivity at the tuned gains (tune/sensitivity.hpp), one line per gain, then the
// combinations of gains the data pins down least.
void print_sensitivity(const Sensitivity& s, const SearchSpace& space) {
  auto percent = [](bool valid, double change, const std::string& why) {
    char text[32];
    if (!valid) return why.rfind("outside", 0) == 0 ? std::string("out of range") : std::string("breaks a rule");
    std::snprintf(text, sizeof text, "%+.3g %%", 100.0 * change);
    return std::string(text);
  };
  std::fprintf(stderr, "sensitivity at the tuned gains (cost %.6g; relative cost change, flown [quadratic model]):\n", s.cost);
  std::fprintf(stderr, "  %-24s %12s %12s %26s %26s\n", "gain", "value", "dJ/dln g", "-10 %", "+10 %");
  for (const GainSensitivity& g : s.gains) {
    char minus[64], plus[64];
    std::snprintf(minus, sizeof minus, "%s [%+.3g %%]", percent(g.flown_minus_valid, g.flown_minus, g.why_minus).c_str(),
                  100.0 * g.predicted_minus);
    std::snprintf(plus, sizeof plus, "%s [%+.3g %%]", percent(g.flown_plus_valid, g.flown_plus, g.why_plus).c_str(),
                  100.0 * g.predicted_plus);
    std::fprintf(stderr, "  %-24s %12.5g %12.4g %26s %26s\n", g.label.c_str(), g.value, g.gradient, minus, plus);
  }
  for (const WeakDirection& w : s.weak) {
    std::fprintf(stderr, "  %s direction (eigenvalue %.3g of the largest):",
                 w.relative_eigenvalue < Sensitivity::kWeak ? "undetermined" : "least determined", w.relative_eigenvalue);
    for (std::size_t k = 0; k < w.combination.size(); ++k)
      if (std::abs(w.combination[k]) >= 0.1)
        std::fprintf(stderr, " %+.2f ln %s", w.combination[k], space.parameters[k].label().c_str());
    std::fprintf(stderr, "\n");
  }
}

void print_start(const TuneOptions& o, const Problem& problem, const TuningSpec& spec, const TuningCost& cost,
                 const JournalRecord& earlier, long replayable, int ranks) {
  if (!o.resume_dir.empty())
    std::cerr << "quadtune tune: resuming from " << o.resume_dir << "/" << kJournalFile << ": " << replayable
              << " evaluations to replay" << (earlier.cut_short ? " (its last record was cut short and is flown again)" : "")
              << "\n";
  std::cerr << "quadtune tune: " << problem.name << ": " << cost.dimension() << " gains, " << cost.scenario_count()
            << " training scenarios, " << spec.threads << " thread(s)"
            << (ranks > 1 ? " on each of " + std::to_string(ranks) + " MPI ranks" : "") << ", seed " << spec.seed << "\n";
}

// A run a signal stopped: what was written, and how to go on.
int print_stopped(int stopped, const TuningResult& result, const Problem& problem, const std::string& out,
                  bool figures) {
  std::cerr << "quadtune tune: interrupted by signal " << stopped << " after " << result.history.size()
            << " evaluations; wrote " << out << "/gains.json"
            << (result.interrupted ? " (the best so far, marked incomplete); continue with quadtune tune --problem " +
                                         problem.file + " --resume " + out
                                   : figures ? " (complete; the figures were not drawn)" : " (complete)")
            << "\n";
  return interrupted_status(stopped);
}

void print_done(const TuneOptions& o, const TuneOutcome& t, const Problem& problem, const TuningCost& cost,
                const std::string& out) {
  for (const GainAtBound& b : gains_at_bounds(cost.space(), t.result.best_theta))
    std::cerr << "quadtune tune: warning: " << b.label << " ended on its " << (b.upper ? "upper" : "lower")
              << " bound " << b.bound << ": widen the search space in " << problem.file << "\n";
  if (o.quiet) return;
  print_sensitivity(*t.sensitivity, cost.space());
  std::cerr << "quadtune tune: cost " << t.result.start.cost << " -> " << t.result.best.cost << " in "
            << t.result.history.size() << " evaluations, " << t.result.wall_s << " s; wrote " << out << "/gains.json\n";
}

int run_tune(const TuneOptions& o) {
  // First: a Ctrl-C reaches every rank of mpirun's process group at once, and a rank still loading
  // the problem without a handler died of it, which ended the job before rank 0 could commit.
  InterruptHandler handler;
  TunableProblem tunable = load_tunable_problem(o.problem_file);
  const Problem& problem = tunable.problem;
  TuningSpec& spec = tunable.tuning;
  const MpiWorld& world = mpi_world();
  if (world.rank() == 0)
    for (const std::string& w : problem.warnings) std::cerr << "quadtune: warning: " << w << "\n";
  apply_tune_overrides(spec, o.overrides);
  // The output directory and the journal to resume, checked before any work (docs/formats.md §0.1).
  if (!o.resume_dir.empty() && world.size() > 1)
    throw InputError("--resume: not under mpirun: resume the run in one process (it replays alone)");
  const std::string out = !o.out_dir.empty() ? o.out_dir : !o.resume_dir.empty() ? o.resume_dir : "results/" + problem.name;
  const bool resuming_in_place = !o.resume_dir.empty() && o.out_dir.empty();
  // Resumed in place, DIR's journal is read whole and written anew: the one input DIR may hold.
  const std::string carried_over = resuming_in_place ? out + "/" + kJournalFile : std::string();
  OutputDirectory::check(out, o.force, "--out", resuming_in_place, carried_over);
  const nlohmann::json fingerprint = journal_fingerprint(problem, spec, tool_description());
  JournalRecord earlier;
  if (!o.resume_dir.empty()) earlier = journal_to_resume(o.resume_dir, fingerprint);
  std::unique_ptr<OutputDirectory> staging;  // rank 0 writes
  if (world.rank() == 0)
    staging = std::make_unique<OutputDirectory>(out, o.force, "--out", resuming_in_place, carried_over);
  const std::string dir = world.rank() == 0 ? staging->path() : std::string();
  const long replayable = static_cast<long>(earlier.entries.size());
  std::unique_ptr<JournalFile> journal;
  if (world.rank() == 0) journal = std::make_unique<JournalFile>(dir + "/" + kJournalFile, fingerprint, std::move(earlier.entries));

  const bool quiet = o.quiet || world.rank() != 0;
  std::unique_ptr<SigkillDeadline> deadline;  // mpirun's SIGKILL follows its SIGTERM (cli/mpi_deadline.hpp)
  if (staging && world.size() > 1)
    deadline = std::make_unique<SigkillDeadline>(
        *staging, SigkillDeadline::Settle::commit, g_interrupt,
        "quadtune tune: mpirun is ending the job: " + out + " holds the journal of the evaluations made; continue "
        "with quadtune tune --problem " + problem.file + " --resume " + out);
  TuningCost cost(problem, spec, spec.threads, &world);
  StderrProgress progress(quiet);
  if (!quiet) print_start(o, problem, spec, cost, earlier, replayable, world.size());
  const TuneOutcome tuned = tune_gains(cost, problem, spec, &progress, &g_interrupt, std::move(journal));
  if (world.rank() != 0) return tuned.result.interrupted ? interrupted_status(tuned.result.interrupted) : 0;
  // Settled by the watchdog, the staging directory is the target now: the files go there.
  const std::string written = !deadline || deadline->finish() ? dir : out;
  const int stopped = write_tuning(problem, spec, cost, tuned, tool_identity(), written, out, o.figures, &g_interrupt);
  staging->commit();
  if (stopped) return print_stopped(stopped, tuned.result, problem, out, o.figures);
  print_done(o, tuned, problem, cost, out);
  return 0;
}

}  // namespace

void add_tune_command(CLI::App& app, Action& run) {
  auto o = std::make_shared<TuneOptions>();
  CLI::App* cmd = app.add_subcommand("tune", "Search a problem's gains with its optimizer pipeline");
  cmd->add_option("--problem", o->problem_file, "Problem file (problems/*.json) with a tuning section")->required();
  cmd->add_option("--out", o->out_dir, "Output directory (default results/<problem>, or DIR of --resume)")->check(non_empty_path());
  cmd->add_flag("--force", o->force, "Replace an existing, non-empty output directory (the whole of it)");
  cmd->add_option("--resume", o->resume_dir,
                  "Continue the interrupted run in DIR: replay DIR/tuning_journal.bin, then fly on (same result bytes)");
  TuneOverrides& v = o->overrides;
  cmd->add_option("--seed", v.seed, "Seed of the optimizers instead of the problem's")->check(whole_number_in(0L, 1L << 53));
  cmd->add_option("--threads", v.threads, "Threads evaluating training scenarios")->check(whole_number_in(1, 256));
  // Checked by StageSpec::validate, the rules of the problem file's own stages.
  auto* algorithm = cmd->add_option("--algorithm", v.algorithm,
                                    "NLopt algorithm for the NLopt stages (e.g. GN_CRS2_LM, LN_BOBYQA, LD_LBFGS)");
  auto* evaluations = cmd->add_option("--max-evaluations", v.max_evaluations, "Evaluation budget of each NLopt stage [1, 1e7]")
                          ->check(whole_number());
  auto* time = cmd->add_option("--max-time", v.max_time_s, "Time budget of each stage in s (0, 86400]")
                   ->check(decimal_number());
  cmd->add_flag("!--no-figures", o->figures, "Do not draw figures or fly the before/after flights");
  cmd->add_flag("--quiet", o->quiet, "Print nothing on success");
  cmd->callback([&run, o, algorithm, evaluations, time] {
    o->overrides.has_algorithm = algorithm->count() > 0;
    o->overrides.has_max_evaluations = evaluations->count() > 0;
    o->overrides.has_max_time = time->count() > 0;
    run = [o] { return run_tune(*o); };
  });
}

}  // namespace quadtune::cli
