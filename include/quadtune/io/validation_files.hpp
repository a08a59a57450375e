#pragma once
// The files of `quadtune validate` (docs/formats.md §7): validation.json (the verdict bound to the
// SHA-256 of the gain set, the problem and the scenario set), scenarios.json and scenarios.csv
// (every scenario: its index, what was drawn, its metrics, its crash), aggregates.csv, and the
// shard files of `validate --shard` that `quadtune merge` combines. Numbers in JSON are written
// shortest-round-trip (nlohmann-json), so a shard read back gives the same doubles and a merged
// run the same bytes as a single one.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "quadtune/sim/monte_carlo.hpp"
#include "quadtune/sim/requirements.hpp"

namespace quadtune {

inline constexpr int kValidationFormatVersion = 1;

// What a validation was run on; the same object heads validation.json and every shard.
//   {"problem": {"file", "sha256", "name"}, "gain_set": {"file", "sha256", "controller", "mode"},
//    "scenarios": {"kind": "disturbance_set", "file", "sha256", "name"} or
//                 {"kind": "problem_validation", "spec": <the section's scenario>},
//    "count": N, "requirements": {"kind": "problem"} or {"kind": "file", "file", "sha256", "name"}}
using ValidationInputs = nlohmann::ordered_json;

struct ValidationVerdict {
  std::vector<RequirementResult> requirements;
  std::vector<MetricSummary> aggregates;
  int crashed = 0;
  int failed = 0;  // scenarios that crashed or broke a requirement's bound on their own flight
  int worst_scenario = -1;  // the lowest severity_score (sim/requirements.hpp), ties to the lower index
  int scenarios = 0;
  bool passed() const;
  // Not passed, yet every requirement on metrics and crashes holds and each failure_probability one
  // that fails does so for want of scenarios: fewer failed than max of those flown, so that more
  // scenarios failing at the same rate would bound it.
  bool not_enough_evidence() const;
  // A failure_probability requirement that fails, with fewer failures than max of the scenarios.
  bool wants_more_scenarios(const RequirementResult& r) const;
  const char* name() const;  // "pass", "fail" or "not_enough_evidence" (validation.json's verdict)
};

// The fewest scenarios, none failing, whose bound at confidence is at most max_probability:
// ceil(ln(1 - confidence) / ln(1 - max_probability)), 59 for 5 % at 95 %.
int scenarios_needed(double max_probability, double confidence);

// The evidence of a verdict (docs/formats.md §7): with f of n scenarios failed, the one-sided
// Clopper-Pearson upper bound on the probability that a scenario of the same world fails, at
// `confidence`: the p with P(X <= f | n, p) = 1 - confidence (f = 0: 1 - (1 - confidence)^(1/n),
// so 0 failures in 59 scenarios bound it by 5 % at 95 %). 1 when f = n.
double failure_probability_bound(int failed, int scenarios, double confidence);
inline constexpr double kEvidenceConfidence = 0.95;

// planned_duration_s: the flights' duration, against which severity_score measures a crash's time.
ValidationVerdict judge(const std::vector<ScenarioOutcome>& outcomes, const std::vector<Requirement>& requirements,
                        FlightMode mode, double planned_duration_s);

nlohmann::ordered_json outcome_to_json(const ScenarioOutcome& outcome);
nlohmann::ordered_json requirement_json(const RequirementResult& result);
// `worst_case`: the summary of validate --worst-case, or null.
std::string validation_json(const ValidationInputs& inputs, const ValidationVerdict& verdict, const std::string& tool,
                            const nlohmann::ordered_json& worst_case = nullptr,
                            const nlohmann::ordered_json& margins = nullptr);
std::string scenarios_json(const ValidationInputs& inputs, const std::vector<ScenarioOutcome>& outcomes);
std::string scenarios_csv(const std::vector<ScenarioOutcome>& outcomes, FlightMode mode);
std::string aggregates_csv(const ValidationVerdict& verdict);

// Shard I of N (1-based I) holds scenarios [first, last) of count: shard_range gives the slice.
std::pair<int, int> shard_range(int shard, int shards, int count);
std::string shard_json(const ValidationInputs& inputs, int shard, int shards, const std::vector<ScenarioOutcome>& outcomes);

struct Shard {
  std::string file;
  ValidationInputs inputs;
  int shard = 0, shards = 0;
  std::vector<ScenarioOutcome> outcomes;
};
Shard load_shard(const std::string& path);
// The same from a shard's text (an MPI rank's share); `name` stands for the file in messages.
Shard shard_from_text(const std::string& text, const std::string& name);
// The outcomes of a complete set of shards, in index order: every shard once, the same inputs, no
// scenario missing (each rule broken is an InputError naming the files).
std::vector<ScenarioOutcome> merge_shards(const std::vector<Shard>& shards);

// The inverse of metrics_to_json (io/flight_files.hpp), for shards read back.
FlightMetrics metrics_from_json(const nlohmann::json& json, const std::string& file, const std::string& pointer);

}  // namespace quadtune
