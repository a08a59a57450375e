#pragma once
// The work of `quadtune validate` and `quadtune merge` (docs/commands.md §4): a gain set
// flown through every scenario of a disturbance set (or of the problem's validation section), the
// requirements judged and the outputs written (docs/formats.md §7): scenarios.json, scenarios.csv,
// aggregates.csv, error_distributions.png, requirement_margins.png, worst_scenario/ (trace and
// figures), report.html and, with --worst-case, worst_case/. validation.json, the verdict, is
// written last by the command. load_validation_job loads and checks every input before anything
// is flown (InputError: bad input).
#include <atomic>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "quadtune/io/disturbance_set.hpp"
#include "quadtune/io/validation_files.hpp"
#include "quadtune/tune/worst_case.hpp"
#include "quadtune/workflow/flight_inputs.hpp"

namespace quadtune {

// What a validation is asked to fly and judge.
struct ValidationRequest {
  std::string problem_file;
  std::string gains_file;         // empty: the problem's starting gain set
  std::string set_file;           // empty: the problem's validation section
  std::string requirements_file;  // empty: the problem's validation requirements
  long count = 0;                 // fly the first `count` scenarios, when has_count
  bool has_count = false;
  bool worst_case = false;        // the worst-case search follows (it needs a disturbance set)
  WorstCaseOptions worst;
};

// Everything a validation reads, loaded and checked.
struct ValidationJob {
  Problem problem;  // flown at the gain set's control rate
  GainSet gains;
  std::unique_ptr<ScenarioSource> source;
  const DisturbanceSet* set = nullptr;  // the source, when it is a disturbance set
  std::vector<Requirement> requirements;
  ValidationInputs inputs;  // every input file and its SHA-256 (validation.json "inputs")
  int count = 0;
};

// InputError naming the option or the file on bad input; the problem's warnings go to `warn`.
ValidationJob load_validation_job(const ValidationRequest& request, const WarningSink& warn);

// "<problem>, <controller>, <count> scenarios": the figures' title.
std::string validation_title(const ValidationJob& job);

// Judges the outcomes and writes under `out` scenarios.json, scenarios.csv, aggregates.csv and,
// with `figures`, the validation figures, worst_scenario/ and report.html (naming `tool`).
ValidationVerdict write_validation_files(const ValidationJob& job, const std::vector<ScenarioOutcome>& outcomes,
                                         const std::string& out, bool figures, const std::string& tool,
                                         const std::atomic<int>* interrupt);

struct WorstCaseOutcome {
  WorstCase found;
  int replay_index = 0;  // the scenario of worst_case_set.json to fly
  bool holds = true;     // every requirement holds at the worst point
  nlohmann::ordered_json summary;  // what validation.json carries (no metrics or history)
};

// The search from scenario `start` (the worst Monte Carlo scenario) of the job's disturbance set,
// written under out/worst_case/: worst_case.json, worst_case_set.json (for simulate) and, with
// `figures`, the flight's trace and figures.
WorstCaseOutcome write_worst_case(const ValidationJob& job, const WorstCaseOptions& options, int start,
                                  const std::string& out, const std::string& title, bool figures);

}  // namespace quadtune
