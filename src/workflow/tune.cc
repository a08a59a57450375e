#include "quadtune/workflow/tune.hpp"

#include <cstdio>
#include <filesystem>
#include <utility>

#include "quadtune/core/rules.hpp"
#include "quadtune/core/strict_json.hpp"
#include "quadtune/io/csv.hpp"
#include "quadtune/io/flight_files.hpp"
#include "quadtune/io/output_files.hpp"
#include "quadtune/io/sha256.hpp"
#include "quadtune/report/figures.hpp"
#include "quadtune/runtime/gain_set_file.hpp"
#include "quadtune/sim/simulation.hpp"
#include "quadtune/workflow/interruption.hpp"

namespace quadtune {
namespace {

// The command-line option that overrides a stage field.
std::string option_for(const std::string& field) {
  if (field == "algorithm") return "--algorithm";
  if (field == "max_evaluations") return "--max-evaluations";
  if (field == "max_time_s") return "--max-time";
  return "the problem's stage field " + field;
}

// A number exactly (hex float): the fingerprint changes with any bit of an option.
std::string exact(double v) {
  char text[40];
  std::snprintf(text, sizeof text, "%a", v);
  return text;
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

// The flights before and after tuning on the problem's own scenario: before/ and after/, each a
// trace, its metrics and its figures.
void write_flights(const Problem& problem, const GainSet& tuned, const std::string& dir,
                   const std::atomic<int>* interrupt) {
  const Scenario scenario = Scenario::realise(problem.scenario);
  for (const auto& [sub, set] : {std::pair{std::string("before"), problem.gain_set}, std::pair{std::string("after"), tuned}}) {
    throw_if_interrupted(interrupt);
    const SimulationResult flight = simulate_flight(problem, set, scenario);
    ensure_directory(dir + "/" + sub);
    write_file_atomically(dir + "/" + sub + "/trace.csv", flight_trace_csv(flight.record, set.type));
    write_file_atomically(dir + "/" + sub + "/metrics.json", metrics_to_json(flight.metrics).dump(2) + "\n");
    write_flight_figures(dir + "/" + sub + "/trace.csv", dir + "/" + sub, problem.name + ", " + sub + " tuning");
    throw_if_interrupted(interrupt);
  }
}

// convergence.png and the flights. A signal during them (gnuplot may have died of the same
// Ctrl-C): the search is complete and written; the figures, half drawn, go, report.json says so
// and the signal is returned.
int write_figures(const Problem& problem, const GainSet& tuned, nlohmann::ordered_json& report, const std::string& dir,
                  const std::atomic<int>* interrupt) {
  try {
    throw_if_interrupted(interrupt);
    write_convergence_figure(dir + "/history.csv", dir + "/convergence.png", problem.name + ": tuning convergence");
    write_flights(problem, tuned, dir, interrupt);
    return 0;
  } catch (const std::exception&) {
    if (interrupt == nullptr || interrupt->load() == 0) throw;
    const int stopped = interrupt->load();
    std::error_code ec;
    for (const char* f : {"convergence.png", "before", "after"}) std::filesystem::remove_all(dir + "/" + f, ec);
    report["interrupted"] = {{"signal", stopped}, {"incomplete", false}, {"figures", "not drawn"}};
    write_file_atomically(dir + "/report.json", report.dump(2) + "\n");
    return stopped;
  }
}

}  // namespace

void apply_tune_overrides(TuningSpec& spec, const TuneOverrides& o) {
  if (o.seed >= 0) spec.seed = static_cast<std::uint64_t>(o.seed);
  if (o.threads > 0) spec.threads = o.threads;
  for (StageSpec& s : spec.stages) {
    if (o.has_algorithm && s.kind == OptimizerKind::nlopt) s.algorithm = o.algorithm;
    if (o.has_max_evaluations && s.kind == OptimizerKind::nlopt) s.max_evaluations = o.max_evaluations;
    if (o.has_max_time) s.max_time_s = o.max_time_s;
  }
  for (const StageSpec& s : spec.stages)
    if (const RuleCheck broken = s.validate()) throw InputError(option_for(broken->field) + ": " + broken->message);
}

nlohmann::json journal_fingerprint(const Problem& problem, const TuningSpec& spec, const std::string& tool) {
  nlohmann::json options;
  options["seed"] = spec.seed;
  for (const StageSpec& s : spec.stages)
    options["stages"].push_back({s.describe(), s.max_evaluations, s.multistart, exact(s.ftol_rel), exact(s.xtol_rel),
                                 s.max_iterations, exact(s.function_tolerance), exact(s.max_time_s)});
  nlohmann::json f;
  f["problem_sha256"] = problem.sha256;
  f["gain_set_sha256"] = sha256_hex(read_file_bytes(problem.gain_set_file));
  f["airframe_sha256"] = sha256_hex(read_file_bytes(problem.airframe_file));
  std::string sets = "none";  // the training sets' SHA-256, in order, joined by '+'
  if (spec.training_set) {
    sets.clear();
    for (const TrainingSetFile& s : spec.training_set->sets) sets += (sets.empty() ? "" : "+") + s.sha256;
  }
  f["training_set_sha256"] = sets;
  f["options_sha256"] = sha256_hex(options.dump());
  f["tool"] = tool;
  return f;
}

JournalRecord journal_to_resume(const std::string& resume_dir, const nlohmann::json& fingerprint) {
  const std::string path = resume_dir + "/" + kJournalFile;
  JournalRecord earlier = read_journal(path);
  if (const std::string field = fingerprint_difference(earlier.fingerprint, fingerprint); !field.empty())
    throw InputError("--resume: " + path + ": the journal was written for another run: " + fingerprint_meaning(field) +
                     " differs (" + field + " " + earlier.fingerprint.value(field, nlohmann::json()).dump() +
                     ", now " + fingerprint[field].dump() + "); start afresh without --resume");
  return earlier;
}

TuneOutcome tune_gains(const TuningCost& cost, const Problem& problem, const TuningSpec& spec, ProgressSink* progress,
                       const std::atomic<int>* interrupt, std::unique_ptr<JournalFile> journal) {
  PipelineControl control;
  control.interrupt = interrupt;
  control.journal = journal.get();
  TuneOutcome outcome;
  outcome.result = run_pipeline(cost, spec.stages, spec.seed, progress, control);
  journal.reset();  // closed: complete on disk
  // The sensitivity flies a few dozen flights more: not for a run a signal stopped.
  if (!outcome.result.interrupted) outcome.sensitivity = sensitivity_at(cost, problem.gain_set, outcome.result.best_theta);
  return outcome;
}

int write_tuning(const Problem& problem, const TuningSpec& spec, const TuningCost& cost, const TuneOutcome& outcome,
                 const ToolIdentity& tool, const std::string& dir, const std::string& out, bool figures,
                 const std::atomic<int>* interrupt) {
  const TuningResult& result = outcome.result;
  const GainSet tuned = tuned_gain_set(problem, spec, cost, result, tool);
  nlohmann::ordered_json report =
      tuning_report(problem, spec, cost, result, outcome.sensitivity ? &*outcome.sensitivity : nullptr);
  // What we write must load: the runtime reads it with the same strict loader.
  const std::string tuned_text = gain_set_to_string(tuned);
  read_gain_set(parse_json_text(tuned_text, out + "/gains.json"), out + "/gains.json");
  write_file_atomically(dir + "/gains.json", tuned_text);
  write_file_atomically(dir + "/history.csv",
                        csv_text(history_columns(cost.space()), history_rows(result, cost.space())));
  write_file_atomically(dir + "/report.json", report.dump(2) + "\n");
  if (result.interrupted) return result.interrupted;
  if (figures) return write_figures(problem, tuned, report, dir, interrupt);
  // --no-figures: a signal after the search (during the sensitivity or the writing) still ends
  // the run with 128 + the signal; the search is complete and report.json says so.
  const int stopped = interrupt != nullptr ? interrupt->load() : 0;
  if (stopped) {
    report["interrupted"] = {{"signal", stopped}, {"incomplete", false}};
    write_file_atomically(dir + "/report.json", report.dump(2) + "\n");
  }
  return stopped;
}

}  // namespace quadtune
