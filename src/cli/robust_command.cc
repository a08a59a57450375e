// quadtune robust: the robust workflow (quadtune/workflow/robust.hpp, docs/robust.md). Tunes in
// rounds, each checked on its own held-out draws of the validation set and retrained on the draws
// that crashed or did worst, then takes the final verdict as `validate` does, on the set's own
// scenarios, which no round flew. Writes under --out (default results/<problem>_robust):
//   gains.json     the chosen round's tuned gain set
//   robust.json    every round: training scenarios, cost, check draws, crashes, requirements, draws added
//   history.csv    the chosen round's evaluations
//   validation/    what `quadtune validate --gains gains.json --set SET` writes, validation.json last
// Exit status: 0 the final verdict passes, 1 it fails, 2 bad input, 130/143 a signal (nothing written).
// Under mpirun the rounds' training scenarios and every check are spread over the ranks.
#include <iostream>
#include <memory>
#include <thread>

#include "cli/commands.hpp"
#include "cli/interrupt.hpp"
#include "cli/mpi_world.hpp"
#include "cli/progress.hpp"
#include "cli/tool_identity.hpp"
#include "cli/warnings.hpp"
#include "quadtune/core/strict_json.hpp"
#include "quadtune/io/csv.hpp"
#include "quadtune/io/output_files.hpp"
#include "quadtune/io/sha256.hpp"
#include "quadtune/report/validation_report.hpp"
#include "quadtune/runtime/gain_set_file.hpp"
#include "quadtune/workflow/robust.hpp"
#include "quadtune/workflow/tune.hpp"
#include "quadtune/workflow/validate.hpp"

namespace quadtune::cli {
namespace {

struct RobustCommandOptions {
  std::string problem_file, set_file, requirements_file, out_dir;
  RobustOptions rounds;
  TuneOverrides overrides;
  long count = 0;
  bool has_count = false, figures = true, quiet = false, force = false;
};

// One line per round on stderr.
class RoundPrinter final : public RoundSink {
 public:
  explicit RoundPrinter(bool quiet) : quiet_(quiet) {}
  void round_done(const RobustRound& r, const RobustOptions& options) override {
    if (quiet_) return;
    std::fprintf(stderr,
                 "quadtune robust: round %d of at most %d: %d training scenarios, cost %.6g -> %.6g in %ld evaluations "
                 "(%.1f s); check on draws %d..%d: %d crashed, %s (worst draw %d, score %.4g, %.1f s)",
                 r.round, options.rounds, r.training_scenarios, r.cost_start, r.cost_best, r.evaluations, r.tune_wall_s,
                 r.check_first, r.check_first + r.check_count - 1, r.check.crashed, r.check.passed() ? "PASS" : "FAIL",
                 r.check_first + r.check.worst_scenario, r.worst_score, r.check_wall_s);
    for (const RequirementResult& q : r.check.requirements)
      if (!q.holds) std::fprintf(stderr, "; fails: %s", q.requirement.describe().c_str());
    if (!r.added.empty()) std::fprintf(stderr, "; adds %zu draws to the training scenarios", r.added.size());
    std::fprintf(stderr, "\n");
  }

 private:
  bool quiet_;
};

// The final verdict: validate's job on the set's own scenarios, flying the gains as gains.json
// holds them (`text`, to be written at out/gains.json).
ValidationJob final_job(const RobustCommandOptions& o, const RobustPlan& plan, const std::string& text,
                        const std::string& out) {
  ValidationRequest request;
  request.problem_file = o.problem_file;
  request.set_file = plan.set.file;
  request.requirements_file = o.requirements_file;
  request.count = o.count;
  request.has_count = o.has_count;
  ValidationJob job = load_validation_job(request, WarningSink());
  job.gains = read_gain_set(parse_json_text(text, out + "/gains.json"), out + "/gains.json");
  job.inputs["gain_set"] = {{"file", out + "/gains.json"}, {"sha256", sha256_hex(text)},
                            {"controller", to_string(job.gains.type)}, {"mode", to_string(job.gains.mode)}};
  return job;
}

int write_outputs(const RobustCommandOptions& o, const RobustPlan& plan, const RobustOutcome& outcome,
                  const ValidationJob& job, const std::vector<ScenarioOutcome>& verdict_flights,
                  const std::string& text, OutputDirectory& staging) {
  const std::string dir = staging.path();
  write_file_atomically(dir + "/gains.json", text);
  write_file_atomically(dir + "/robust.json", robust_json(plan, o.rounds, outcome).dump(2) + "\n");
  const SearchSpace& space = outcome.spec.space;
  write_file_atomically(dir + "/history.csv", csv_text(history_columns(space), history_rows(outcome.result, space)));
  ensure_directory(dir + "/validation");
  const ValidationVerdict verdict =
      write_validation_files(job, verdict_flights, dir + "/validation", o.figures, tool_description(), &g_interrupt);
  throw_if_interrupted();
  write_file_atomically(dir + "/validation/validation.json", validation_json(job.inputs, verdict, tool_description()));
  staging.commit();
  if (!o.quiet) {
    const RobustRound& chosen = outcome.rounds[static_cast<std::size_t>(outcome.chosen)];
    std::cout << "robust: round " << chosen.round << " of " << outcome.rounds.size() << " kept ("
              << (chosen.check.passed() ? "its check passed" : "no check passed; the best check") << ")\n"
              << "final verdict on the set's own scenarios 0.." << job.count - 1
              << " (no round trained or checked on them):\n"
              << validation_summary(verdict, job.problem.mode, job.count) << "wrote " << staging.target() << "\n";
  }
  return verdict.passed() ? 0 : 1;
}

int run_robust_command(const RobustCommandOptions& o) {
  const MpiWorld& world = mpi_world();
  RobustPlan plan = plan_robust(o.problem_file, o.set_file, o.requirements_file);
  apply_tune_overrides(plan.tunable.tuning, o.overrides);
  const Problem& problem = plan.tunable.problem;
  const bool quiet = o.quiet || world.rank() != 0;
  if (!quiet)
    for (const std::string& w : problem.warnings) std::cerr << "quadtune: warning: " << w << "\n";
  const std::string out = !o.out_dir.empty() ? o.out_dir : "results/" + problem.name + "_robust";
  OutputDirectory::check(out, o.force, "--out");
  // The final verdict's job, loaded (and its --count checked) before any work.
  final_job(o, plan, gain_set_to_string(problem.gain_set), out);
  std::unique_ptr<OutputDirectory> staging;
  const int threads = plan.tunable.tuning.threads;
  return run_interruptible("robust", "nothing written", [&] {
    if (world.rank() == 0) staging = std::make_unique<OutputDirectory>(out, o.force, "--out");
    StderrProgress progress(quiet);
    RoundPrinter printer(quiet);
    const RobustOutcome outcome =
        run_robust(plan, o.rounds, tool_identity(), threads, &world, &progress, &printer, &g_interrupt);
    const std::string text = gain_set_to_string(outcome.gains);
    const ValidationJob job = final_job(o, plan, text, out);
    const std::vector<ScenarioOutcome> flights = fly_on_every_process(
        job.problem, job.gains, *job.source, job.count, std::max(threads, 1), world, &g_interrupt);
    const int status = world.rank() == 0 ? write_outputs(o, plan, outcome, job, flights, text, *staging) : 0;
    return world.broadcast_from_root(status);
  });
}

}  // namespace

void add_robust_command(CLI::App& app, Action& run) {
  auto o = std::make_shared<RobustCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "robust", "Tune in rounds checked on held-out draws of a disturbance set, retraining on the worst, then validate");
  cmd->add_option("--problem", o->problem_file, "Problem file with a tuning section")->required();
  cmd->add_option("--set", o->set_file,
                  "Disturbance set the rounds check on and the final verdict flies (default: the training set, when one)")
      ->check(non_empty_path());
  cmd->add_option("--requirements", o->requirements_file, "Requirements file (default: the problem's validation requirements)")
      ->check(non_empty_path());
  cmd->add_option("--out", o->out_dir, "Output directory (default results/<problem>_robust)")->check(non_empty_path());
  cmd->add_flag("--force", o->force, "Replace an existing, non-empty output directory (the whole of it)");
  RobustOptions& r = o->rounds;
  cmd->add_option("--rounds", r.rounds, "Tunings at most [1, 100]")->check(whole_number_in(1, RobustOptions::kMaxRounds));
  cmd->add_option("--check-count", r.check_count, "Held-out draws each round's check flies")
      ->check(whole_number_in(1, RobustOptions::kMaxCheckCount));
  cmd->add_option("--add-worst", r.add_worst, "Worst draws of a failed check (besides the crashed) added [0, 1000]")
      ->check(whole_number_in(0, RobustOptions::kMaxAdded));
  cmd->add_option("--max-added", r.max_added, "Draws added per round at most [1, 1000]")
      ->check(whole_number_in(1, RobustOptions::kMaxAdded));
  auto* count = cmd->add_option("--count", o->count, "Scenarios of the set the final verdict flies (default: all)")
                    ->check(whole_number());
  TuneOverrides& v = o->overrides;
  cmd->add_option("--seed", v.seed, "Seed of the optimizers instead of the problem's")->check(whole_number_in(0L, 1L << 53));
  cmd->add_option("--threads", v.threads, "Threads flying scenarios")->check(whole_number_in(1, 256));
  auto* evaluations = cmd->add_option("--max-evaluations", v.max_evaluations, "Evaluation budget of each NLopt stage")
                          ->check(whole_number());
  cmd->add_flag("!--no-figures", o->figures, "Do not draw the validation figures");
  cmd->add_flag("--quiet", o->quiet, "Print nothing on success");
  cmd->callback([&run, o, count, evaluations] {
    o->has_count = count->count() > 0;
    o->overrides.has_max_evaluations = evaluations->count() > 0;
    run = [o] { return run_robust_command(*o); };
  });
}

}  // namespace quadtune::cli
