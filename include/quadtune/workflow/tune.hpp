#pragma once
// The work of `quadtune tune` (docs/commands.md §2): a problem's gains searched with its
// optimizer pipeline, every evaluation journalled (io/tuning_journal.hpp) so that an interrupted run
// can be resumed, and the outputs written into a directory: gains.json (the tuned gain set, the
// format the runtime consumes), history.csv (every evaluation), report.json, convergence.png and
// before/ and after/ flights with figures.
#include <atomic>
#include <memory>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "quadtune/io/tuning_journal.hpp"
#include "quadtune/tune/sensitivity.hpp"
#include "quadtune/tune/tuning_record.hpp"

namespace quadtune {

// The command line's overrides of the problem's tuning section.
struct TuneOverrides {
  long seed = -1;  // the optimizers' seed, when >= 0
  int threads = 0;  // > 0: threads evaluating training scenarios
  // Every NLopt stage's algorithm and evaluation budget, and every stage's time budget, when given.
  std::string algorithm;
  long max_evaluations = -1;
  double max_time_s = -1.0;
  bool has_algorithm = false, has_max_evaluations = false, has_max_time = false;
};

// Applies the overrides; the overridden stages obey the file's own rules (StageSpec::validate):
// InputError naming the option otherwise.
void apply_tune_overrides(TuningSpec& spec, const TuneOverrides& overrides);

// What a journal must have been written for to be replayed (docs/formats.md §9): the bytes of
// the problem, its starting gain set, airframe and training set, the effective options (seed and
// every stage; not the thread count, which changes no byte) and the build (`tool`).
nlohmann::json journal_fingerprint(const Problem& problem, const TuningSpec& spec, const std::string& tool);

// The journal of resume_dir, when it was written for a run of this fingerprint; InputError
// naming --resume, the file and the first input that differs otherwise.
JournalRecord journal_to_resume(const std::string& resume_dir, const nlohmann::json& fingerprint);

struct TuneOutcome {
  TuningResult result;
  std::optional<Sensitivity> sensitivity;  // at the tuned gains; none when a signal stopped the search
};

// The pipeline from the problem's starting gains, each evaluation put in `journal` (when not null;
// closed when the search ends), then the sensitivity at the best gains. A collective under MPI.
TuneOutcome tune_gains(const TuningCost& cost, const Problem& problem, const TuningSpec& spec, ProgressSink* progress,
                       const std::atomic<int>* interrupt, std::unique_ptr<JournalFile> journal);

// Writes the outputs into `dir` (the staging directory of `out`, which error messages name):
// gains.json (checked to load first), history.csv and report.json, then with `figures` (and
// unless the search was interrupted) convergence.png and the before/ and after/ flights. A signal
// during the figures removes them and marks report.json. Returns the signal that stopped the run
// (the search's or the figures'), 0 when none did.
int write_tuning(const Problem& problem, const TuningSpec& spec, const TuningCost& cost, const TuneOutcome& outcome,
                 const ToolIdentity& tool, const std::string& dir, const std::string& out, bool figures,
                 const std::atomic<int>* interrupt);

}  // namespace quadtune
