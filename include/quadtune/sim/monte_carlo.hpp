#pragma once
// Many flights of one gain set: the scenarios of a source (a disturbance set, or the Monte Carlo
// samples of a problem's validation section), flown in parallel. Scenario k is a function of the
// source and k alone (counter-based seeding, sim/scenario.hpp and io/disturbance_set.hpp), and each
// outcome is stored at its index, so the outcomes are the same on any number of threads, processes
// or shards.
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "quadtune/sim/flight_record.hpp"
#include "quadtune/sim/problem.hpp"
#include "quadtune/sim/scenario.hpp"

namespace quadtune {

// Scenario k of a source and what was drawn for it (for metrics and replay).
struct DrawnScenario {
  Scenario scenario;
  // A disturbance set's: {"set": name, "file": path, "sha256": hex, "index": k, "entry": i,
  //  "sample": j or null, "parameters": {pointer: drawn value, ...}}; a validation section's:
  //  {"validation": problem name, "index": k}.
  nlohmann::json record;
};

// A continuous parameter of a scenario that the worst-case search may move within [low, high].
struct SearchableParameter {
  std::string path;  // where it sits in the scenario (a JSON pointer into a set's template)
  double low = 0.0, high = 0.0;
  double drawn = 0.0;  // its value in the scenario as drawn
};

class ScenarioSource {
 public:
  virtual ~ScenarioSource() = default;
  virtual int size() const = 0;
  // Scenario k, 0 <= k < size(); const and safe to call from several threads at once.
  virtual DrawnScenario draw(int k) const = 0;
  // The parameters of scenario k a worst-case search may move (none by default), and scenario k
  // with other values of them (every other draw, the seed included, unchanged).
  virtual std::vector<SearchableParameter> search_box(int /*k*/) const { return {}; }
  virtual DrawnScenario draw_with(int k, const std::vector<double>& /*values*/) const { return draw(k); }
};

// The problem's validation section: sample k = Scenario::realise_sample(spec, k), k < count.
class ValidationSamples final : public ScenarioSource {
 public:
  ValidationSamples(std::string problem_name, ScenarioSpec spec, int count)
      : problem_name_(std::move(problem_name)), spec_(std::move(spec)), count_(count) {}
  int size() const override { return count_; }
  DrawnScenario draw(int k) const override;

 private:
  std::string problem_name_;
  ScenarioSpec spec_;
  int count_;
};

struct ScenarioOutcome {
  int index = 0;
  nlohmann::json drawn;     // DrawnScenario::record
  nlohmann::json scenario;  // the realised values, as the caller's describe() wrote them
  FlightMetrics metrics;
};

using DescribeScenario = std::function<nlohmann::json(const Scenario&)>;
// Called after each flight with the number flown so far (from the worker threads, one at a time).
using FlownCallback = std::function<void(int flown, int total)>;

// Flies scenarios [first, last) of `source` with `gains` on `threads` threads (>= 1); outcome i is
// scenario first + i. An exception in any flight is rethrown here after every thread has stopped.
std::vector<ScenarioOutcome> fly_scenarios(const Problem& problem, const GainSet& gains, const ScenarioSource& source,
                                           int first, int last, int threads, const DescribeScenario& describe,
                                           const FlownCallback& on_flown = {});

}  // namespace quadtune
