#pragma once
// The robust workflow (`quadtune robust`, docs/robust.md): gains tuned on the world they will be
// validated in. Round r tunes on the training scenarios (from the best gains so far), then checks
// the tuned gains against the requirements on held-out draws of the validation set
// (DrawPool::check, draws [r M, (r + 1) M): no round checks on another's, none is a training
// draw or one of the set's own scenarios); a check that fails adds every crashed draw and the
// worst ones to the training scenarios, and the next round re-tunes. The rounds end when a check
// passes or the round budget is spent; the gains of the best round are kept. The final verdict is
// `validate`'s, on the set's own scenarios, which no round flew (the command takes it).
#include <atomic>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "quadtune/io/disturbance_set.hpp"
#include "quadtune/io/problem_file.hpp"
#include "quadtune/io/validation_files.hpp"
#include "quadtune/tune/tuner.hpp"
#include "quadtune/tune/tuning_record.hpp"

namespace quadtune {

struct RobustOptions {
  int rounds = 4;          // at most this many tunings
  int check_count = 50;    // held-out draws flown by each round's check
  int add_worst = 2;       // the worst draws of a failed check that did not crash, added
  int max_added = 8;       // draws added per round at most (crashed ones first)
  static constexpr int kMaxRounds = 100, kMaxCheckCount = 100000, kMaxAdded = 1000;
};

// What the rounds tune on and check against, loaded and checked (InputError names the file).
struct RobustPlan {
  TunableProblem tunable;
  DisturbanceSet set;  // the validation set: the check draws and the final verdict's scenarios
  std::vector<Requirement> requirements;
};

struct RobustRound {
  int round = 0;                // 1-based
  int training_scenarios = 0;   // tuned on
  double cost_start = 0.0, cost_best = 0.0;  // the round's own cost (its training scenarios)
  long evaluations = 0;
  double tune_wall_s = 0.0, check_wall_s = 0.0;
  int check_first = 0, check_count = 0;  // the draws of DrawPool::check flown
  ValidationVerdict check;
  double worst_score = 0.0;     // severity_score of the worst draw (sim/requirements.hpp)
  std::vector<int> added;       // check draws added to the training scenarios after the round
  GainSet gains;                // tuned
};

struct RobustOutcome {
  std::vector<RobustRound> rounds;
  int chosen = 0;        // index into rounds: the first whose check passed, else the best check
  GainSet gains;         // the chosen round's tuned gain set
  TuningSpec spec;       // the chosen round's training scenarios and normalisers
  TuningResult result;   // the chosen round's search
};

// Told as each round ends (on every process of a job).
struct RoundSink {
  virtual ~RoundSink() = default;
  virtual void round_done(const RobustRound& round, const RobustOptions& options) = 0;
};

// The problem (its tuning section as overridden by the caller afterwards), the validation set
// (set_file; empty: the training set, when it names exactly one) and the requirements
// (requirements_file; empty: the problem's validation requirements).
RobustPlan plan_robust(const std::string& problem_file, const std::string& set_file,
                       const std::string& requirements_file);

// The rounds. The cost's normalisers are the first round's, held for every round, so that the
// rounds' costs compare. Under MPI (group of several processes) the training scenarios and the
// check draws are spread over the processes; every process returns the same outcome.
RobustOutcome run_robust(const RobustPlan& plan, const RobustOptions& options, const ToolIdentity& tool, int threads,
                         const ProcessGroup* group, ProgressSink* progress, RoundSink* rounds,
                         const std::atomic<int>* interrupt);

// robust.json: the rounds (training scenarios, cost, evaluations, the check's draws, crashes,
// requirements and worst draw, the draws added), the chosen round and the options.
nlohmann::ordered_json robust_json(const RobustPlan& plan, const RobustOptions& options, const RobustOutcome& outcome);

// Scenarios [0, count) of `source` flown with `gains`; under MPI each process flies its slice (as
// `validate` does) and every process gets every outcome, in index order.
std::vector<ScenarioOutcome> fly_on_every_process(const Problem& problem, const GainSet& gains,
                                                  const ScenarioSource& source, int count, int threads,
                                                  const ProcessGroup& group, const std::atomic<int>* interrupt);

// The draws of DrawPool::check [first, first + count) of a set, as a scenario source.
class HeldOutDraws final : public ScenarioSource {
 public:
  HeldOutDraws(const DisturbanceSet& set, DrawPool pool, int first, int count)
      : set_(set), pool_(pool), first_(first), count_(count) {}
  int size() const override { return count_; }
  DrawnScenario draw(int k) const override { return set_.draw_held_out(pool_, first_ + k); }

 private:
  const DisturbanceSet& set_;
  DrawPool pool_;
  int first_, count_;
};

}  // namespace quadtune
