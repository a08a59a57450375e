// quadtune tune: searches a problem's gains with its optimizer pipeline and writes, under
// results/<problem>/: gains.json (the tuned gain set, the format the runtime consumes), history.csv
// (every evaluation), report.json, convergence.png and before/ and after/ flights with figures.
// Under `mpirun -n K` every rank runs the pipeline in lockstep on its share of the training
// scenarios (tune/process_group.hpp); rank 0 alone talks and writes, the same bytes as one process.
// The output directory is checked before any work and replaced whole (io/output_files.hpp);
// every evaluation goes to tuning_journal.bin (io/tuning_journal.hpp) as it is made. Ctrl-C or
// SIGTERM stops the search after the evaluation in flight: the best gain set so far is written,
// marked incomplete, and the exit status is 130 (143); --resume DIR replays the journal and goes on.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "cli/tool_identity.hpp"
#include "cli/mpi_world.hpp"
#include "cli/interrupt.hpp"
#include "cli/progress.hpp"
#include "quadtune/core/strict_json.hpp"
#include "quadtune/io/csv.hpp"
#include "quadtune/io/flight_files.hpp"
#include "quadtune/runtime/gain_set_file.hpp"
#include "quadtune/io/output_files.hpp"
#include "quadtune/io/problem_file.hpp"
#include "quadtune/io/sha256.hpp"
#include "quadtune/io/tuning_journal.hpp"
#include "quadtune/core/rules.hpp"
#include "quadtune/report/figures.hpp"
#include "quadtune/sim/simulation.hpp"
#include "quadtune/tune/tuner.hpp"
#include "quadtune/tune/tuning_record.hpp"

namespace quadtune::cli {
namespace {

struct TuneOptions {
  std::string problem_file, out_dir, algorithm, resume_dir;
  long seed = -1, max_evaluations = -1;
  int threads = 0;
  double max_time_s = -1.0;
  bool figures = true, quiet = false, force = false;
  // Which overrides were given (a value the user gave is never mistaken for "not given").
  bool has_algorithm = false, has_max_evaluations = false, has_max_time = false;
};

// The command-line option that overrides a stage field.
std::string option_for(const std::string& field) {
  if (field == "algorithm") return "--algorithm";
  if (field == "max_evaluations") return "--max-evaluations";
  if (field == "max_time_s") return "--max-time";
  return "the problem's stage field " + field;
}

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

// A number exactly (hex float): the fingerprint changes with any bit of an option.
std::string exact(double v) {
  char text[40];
  std::snprintf(text, sizeof text, "%a", v);
  return text;
}

// What a journal must have been written for to be replayed (docs/formats.md §9): the bytes of
// the problem, its starting gain set, airframe and training set, the effective options (seed and
// every stage; not the thread count, which changes no byte) and the build.
nlohmann::json journal_fingerprint(const Problem& problem, const TuningSpec& spec) {
  nlohmann::json options;
  options["seed"] = spec.seed;
  for (const StageSpec& s : spec.stages)
    options["stages"].push_back({s.describe(), s.max_evaluations, s.multistart, exact(s.ftol_rel), exact(s.xtol_rel),
                                 s.max_iterations, exact(s.function_tolerance), exact(s.max_time_s)});
  nlohmann::json f;
  f["problem_sha256"] = problem.sha256;
  f["gain_set_sha256"] = sha256_hex(read_file_bytes(problem.gain_set_file));
  f["airframe_sha256"] = sha256_hex(read_file_bytes(problem.airframe_file));
  f["training_set_sha256"] = spec.training_set ? spec.training_set->sha256 : std::string("none");
  f["options_sha256"] = sha256_hex(options.dump());
  f["tool"] = tool_description();
  return f;
}

// What each fingerprint field stands for, in an error message.
std::string fingerprint_meaning(const std::string& field) {
  if (field == "problem_sha256") return "the problem file";
  if (field == "gain_set_sha256") return "the starting gain set file";
  if (field == "airframe_sha256") return "the airframe file";
  if (field == "training_set_sha256") return "the training set file";
  if (field == "options_sha256") return "the options (--seed, --algorithm, --max-evaluations, --max-time or the stages)";
  if (field == "tool") return "the quadtune build";
  return field;
}

int run_tune(const TuneOptions& o) {
  TunableProblem tunable = load_tunable_problem(o.problem_file);
  const Problem& problem = tunable.problem;
  TuningSpec& spec = tunable.tuning;
  const MpiWorld& world = mpi_world();
  if (world.rank() == 0)
    for (const std::string& w : problem.warnings) std::cerr << "quadtune: warning: " << w << "\n";
  if (o.seed >= 0) spec.seed = static_cast<std::uint64_t>(o.seed);
  if (o.threads > 0) spec.threads = o.threads;
  for (StageSpec& s : spec.stages) {
    if (o.has_algorithm && s.kind == OptimizerKind::nlopt) s.algorithm = o.algorithm;
    if (o.has_max_evaluations && s.kind == OptimizerKind::nlopt) s.max_evaluations = o.max_evaluations;
    if (o.has_max_time) s.max_time_s = o.max_time_s;
  }
  // The overridden stages obey the file's own rules (StageSpec::validate).
  for (const StageSpec& s : spec.stages)
    if (const RuleCheck broken = s.validate()) throw InputError(option_for(broken->field) + ": " + broken->message);
  // The output directory and the journal to resume, checked before any work (docs/formats.md §0.1).
  if (!o.resume_dir.empty() && world.size() > 1)
    throw InputError("--resume: not under mpirun: resume the run in one process (it replays alone)");
  const std::string out = !o.out_dir.empty() ? o.out_dir : !o.resume_dir.empty() ? o.resume_dir : "results/" + problem.name;
  const bool resuming_in_place = !o.resume_dir.empty() && o.out_dir.empty();
  OutputDirectory::check(out, o.force, "--out", resuming_in_place);
  const nlohmann::json fingerprint = journal_fingerprint(problem, spec);
  JournalRecord earlier;
  if (!o.resume_dir.empty()) {
    const std::string path = o.resume_dir + "/" + kJournalFile;
    earlier = read_journal(path);
    if (const std::string field = fingerprint_difference(earlier.fingerprint, fingerprint); !field.empty())
      throw InputError("--resume: " + path + ": the journal was written for another run: " + fingerprint_meaning(field) +
                       " differs (" + field + " " + earlier.fingerprint.value(field, nlohmann::json()).dump() +
                       ", now " + fingerprint[field].dump() + "); start afresh without --resume");
  }
  std::unique_ptr<OutputDirectory> staging;  // rank 0 writes
  if (world.rank() == 0) staging = std::make_unique<OutputDirectory>(out, o.force, "--out", resuming_in_place);
  const std::string dir = world.rank() == 0 ? staging->path() : std::string();
  const long replayable = static_cast<long>(earlier.entries.size());
  std::unique_ptr<JournalFile> journal;
  if (world.rank() == 0) journal = std::make_unique<JournalFile>(dir + "/" + kJournalFile, fingerprint, std::move(earlier.entries));

  const bool quiet = o.quiet || world.rank() != 0;
  InterruptHandler handler;
  TuningCost cost(problem, spec, spec.threads, &world);
  StderrProgress progress(quiet);
  if (!quiet && !o.resume_dir.empty())
    std::cerr << "quadtune tune: resuming from " << o.resume_dir << "/" << kJournalFile << ": " << replayable
              << " evaluations to replay" << (earlier.cut_short ? " (its last record was cut short and is flown again)" : "")
              << "\n";
  if (!quiet)
    std::cerr << "quadtune tune: " << problem.name << ": " << cost.dimension() << " gains, " << cost.scenario_count()
              << " training scenarios, " << spec.threads << " thread(s)"
              << (world.size() > 1 ? " on each of " + std::to_string(world.size()) + " MPI ranks" : "") << ", seed "
              << spec.seed << "\n";
  PipelineControl control;
  control.interrupt = &g_interrupt;
  control.journal = journal.get();
  const TuningResult result = run_pipeline(cost, spec.stages, spec.seed, &progress, control);
  journal.reset();  // closed: complete on disk
  // The sensitivity flies a few dozen flights more: not for a run a signal stopped.
  const std::optional<Sensitivity> sensitivity =
      result.interrupted ? std::nullopt : std::optional(sensitivity_at(cost, problem.gain_set, result.best_theta));
  if (world.rank() != 0) return result.interrupted ? interrupted_status(result.interrupted) : 0;

  const GainSet tuned = tuned_gain_set(problem, spec, cost, result, tool_identity());
  nlohmann::ordered_json report = tuning_report(problem, spec, cost, result, sensitivity ? &*sensitivity : nullptr);

  // What we write must load: the runtime reads it with the same strict loader.
  const std::string tuned_text = gain_set_to_string(tuned);
  read_gain_set(parse_json_text(tuned_text, out + "/gains.json"), out + "/gains.json");
  write_file_atomically(dir + "/gains.json", tuned_text);
  write_file_atomically(dir + "/history.csv",
                        csv_text(history_columns(cost.space()), history_rows(result, cost.space())));
  write_file_atomically(dir + "/report.json", report.dump(2) + "\n");
  int stopped = result.interrupted;
  if (o.figures && !stopped) {
    try {
      throw_if_interrupted();
      write_convergence_figure(dir + "/history.csv", dir + "/convergence.png", problem.name + ": tuning convergence");
      const Scenario scenario = Scenario::realise(problem.scenario);
      for (const auto& [sub, set] : {std::pair{std::string("before"), problem.gain_set}, std::pair{std::string("after"), tuned}}) {
        throw_if_interrupted();
        const SimulationResult flight = simulate_flight(problem, set, scenario);
        ensure_directory(dir + "/" + sub);
        write_file_atomically(dir + "/" + sub + "/trace.csv", flight_trace_csv(flight.record, set.type));
        write_file_atomically(dir + "/" + sub + "/metrics.json", metrics_to_json(flight.metrics).dump(2) + "\n");
        write_flight_figures(dir + "/" + sub + "/trace.csv", dir + "/" + sub, problem.name + ", " + sub + " tuning");
        throw_if_interrupted();
      }
    } catch (const std::exception&) {
      // A signal during the figures (gnuplot may have died of the same Ctrl-C): the search is
      // complete and written; the figures, half drawn, go.
      if (g_interrupt.load() == 0) throw;
      stopped = g_interrupt.load();
      std::error_code ec;
      for (const char* f : {"convergence.png", "before", "after"}) std::filesystem::remove_all(dir + "/" + f, ec);
      report["interrupted"] = {{"signal", stopped}, {"incomplete", false}, {"figures", "not drawn"}};
      write_file_atomically(dir + "/report.json", report.dump(2) + "\n");
    }
  }
  staging->commit();
  if (stopped) {
    std::cerr << "quadtune tune: interrupted by signal " << stopped << " after " << result.history.size()
              << " evaluations; wrote " << out << "/gains.json"
              << (result.interrupted ? " (the best so far, marked incomplete); continue with quadtune tune --problem " +
                                           problem.file + " --resume " + out
                                     : " (complete; the figures were not drawn)")
              << "\n";
    return interrupted_status(stopped);
  }
  for (const GainAtBound& b : gains_at_bounds(cost.space(), result.best_theta))
    std::cerr << "quadtune tune: warning: " << b.label << " ended on its " << (b.upper ? "upper" : "lower")
              << " bound " << b.bound << ": widen the search space in " << problem.file << "\n";
  if (!o.quiet) print_sensitivity(*sensitivity, cost.space());
  if (!o.quiet)
    std::cerr << "quadtune tune: cost " << result.start.cost << " -> " << result.best.cost << " in "
              << result.history.size() << " evaluations, " << result.wall_s << " s; wrote " << out << "/gains.json\n";
  return 0;
}

}  // namespace

void add_tune_command(CLI::App& app, Action& run) {
  auto o = std::make_shared<TuneOptions>();
  CLI::App* cmd = app.add_subcommand("tune", "Search a problem's gains with its optimizer pipeline");
  cmd->add_option("--problem", o->problem_file, "Problem file (problems/*.json) with a tuning section")->required();
  cmd->add_option("--out", o->out_dir, "Output directory (default results/<problem>, or DIR of --resume)");
  cmd->add_flag("--force", o->force, "Replace an existing, non-empty output directory (the whole of it)");
  cmd->add_option("--resume", o->resume_dir,
                  "Continue the interrupted run in DIR: replay DIR/tuning_journal.bin, then fly on (same result bytes)");
  cmd->add_option("--seed", o->seed, "Seed of the optimizers instead of the problem's")->check(whole_number_in(0L, 1L << 53));
  cmd->add_option("--threads", o->threads, "Threads evaluating training scenarios")->check(whole_number_in(1, 256));
  // Checked by StageSpec::validate, the rules of the problem file's own stages.
  auto* algorithm = cmd->add_option("--algorithm", o->algorithm,
                                    "NLopt algorithm for the NLopt stages (e.g. GN_CRS2_LM, LN_BOBYQA, LD_LBFGS)");
  auto* evaluations = cmd->add_option("--max-evaluations", o->max_evaluations, "Evaluation budget of each NLopt stage [1, 1e7]");
  auto* time = cmd->add_option("--max-time", o->max_time_s, "Time budget of each stage in s (0, 86400]");
  cmd->add_flag("!--no-figures", o->figures, "Do not draw figures or fly the before/after flights");
  cmd->add_flag("--quiet", o->quiet, "Print nothing on success");
  cmd->callback([&run, o, algorithm, evaluations, time] {
    o->has_algorithm = algorithm->count() > 0;
    o->has_max_evaluations = evaluations->count() > 0;
    o->has_max_time = time->count() > 0;
    run = [o] { return run_tune(*o); };
  });
}

}  // namespace quadtune::cli
