#pragma once
// The work of `quadtune compare` (issue 11, "the paper's Table 1 measured fairly"; docs/commands.md
// §7): each controller of a problem's comparison (the problem's own controller from
// its gain_set and tuning section, the others from the "comparison" section) tuned with the same
// pipeline, training scenarios, cost and budget, then validated on the same scenarios with
// validate's machinery (sim/monte_carlo, sim/requirements). plan_comparison loads and checks every
// input before anything is tuned or written (InputError: bad input); compare_controller tunes and
// validates one controller and writes its <controller>/{gains.json, report.json, history.csv};
// write_comparison writes comparison.{csv,md,json} and the figures (report/comparison.hpp).
#include <atomic>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "quadtune/io/problem_file.hpp"
#include "quadtune/report/comparison.hpp"
#include "quadtune/sim/monte_carlo.hpp"
#include "quadtune/tune/tuner.hpp"

namespace quadtune {

// What the command line asks of a comparison: the same overrides for every controller, so the
// budget stays equal.
struct CompareRequest {
  std::string problem_file;
  std::string controllers;  // comma-separated; empty: every controller the problem names
  std::string set_file;     // the disturbance set to validate on; empty: the problem's validation section
  long count = 0;           // validate on the first `count` scenarios, when has_count
  bool has_count = false;
  long seed = -1;           // the optimizers' seed instead of the problem's, when >= 0
  long max_evaluations = -1;  // each NLopt stage's budget, when has_max_evaluations
  bool has_max_evaluations = false;
  int threads = 0;          // > 0: the tuning's threads instead of the problem's
};

// One controller to tune: its name, starting gain set (and its file) and search space.
struct ComparedEntrant {
  std::string name;
  std::string file;
  GainSet start;
  SearchSpace space;
};

// Everything a comparison reads, loaded and checked.
struct ComparisonPlan {
  TunableProblem tunable;  // its comparison and validation sections are present
  TuningSpec spec;         // the problem's tuning with the request's overrides
  std::vector<ComparedEntrant> entrants;  // the chosen controllers, in the order named
  std::unique_ptr<ScenarioSource> source;  // the validation scenarios
  nlohmann::ordered_json scenarios;        // what they are (comparison.json "scenarios"), and count
  int count = 0;                           // scenarios flown, the first of the source's
};

// Throws InputError naming the option or the problem file's field on bad input.
ComparisonPlan plan_comparison(const CompareRequest& request);

// The comparison's record without its controllers (they are added as they are compared).
ComparisonRun comparison_run(const ComparisonPlan& plan, const std::string& tool);

// How one controller is compared.
struct CompareControl {
  int threads = 1;                         // validation flights (the tuning's come from the plan's spec)
  ProgressSink* progress = nullptr;        // the tuning's progress
  const std::atomic<int>* interrupt = nullptr;  // a signal: Interrupted is thrown
  ToolIdentity tool;                       // recorded in the tuned gain set
};

// Tunes `entrant` on the plan's problem, writes out_dir/<name>/{gains.json, report.json,
// history.csv}, validates the gain set read back from gains.json on the plan's scenarios (as
// quadtune validate --gains would) and flies each scenario again for the window's metrics and the
// effort above feedforward. trace, when not null: one flight of the problem's own scenario.
ControllerComparison compare_controller(const ComparisonPlan& plan, const ComparedEntrant& entrant,
                                        const ComparisonRun& run, const std::string& out_dir,
                                        const CompareControl& control, ErrorTrace* trace);

// comparison.csv, comparison.md, the figures (when `figures`) and, last (a comparison.json present
// means every other file is complete), comparison.json, under out_dir.
void write_comparison(const ComparisonRun& run, const std::vector<ErrorTrace>& traces, const std::string& out_dir,
                      bool figures, const std::atomic<int>* interrupt);

}  // namespace quadtune
