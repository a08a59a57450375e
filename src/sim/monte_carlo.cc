#include "quadtune/sim/monte_carlo.hpp"

#include <mutex>
#include <stdexcept>

#include "quadtune/sim/parallel_for.hpp"
#include "quadtune/sim/simulation.hpp"

namespace quadtune {

DrawnScenario ValidationSamples::draw(int k) const {
  if (k < 0 || k >= count_)
    throw std::out_of_range("validation sample " + std::to_string(k) + " of " + problem_name_ + ": it has samples 0.." +
                            std::to_string(count_ - 1));
  return {Scenario::realise_sample(spec_, k), {{"validation", problem_name_}, {"index", k}}};
}

std::vector<ScenarioOutcome> fly_scenarios(const Problem& problem, const GainSet& gains, const ScenarioSource& source,
                                           int first, int last, int threads, const DescribeScenario& describe,
                                           const FlownCallback& on_flown) {
  if (first < 0 || last > source.size() || first > last)
    throw std::out_of_range("fly_scenarios: [" + std::to_string(first) + ", " + std::to_string(last) +
                            ") is not inside the source's 0.." + std::to_string(source.size()));
  const int total = last - first;
  std::vector<ScenarioOutcome> outcomes(static_cast<std::size_t>(total));
  std::mutex report_mutex;
  int flown = 0;
  parallel_for(total, threads, [&](int i) {
    const int k = first + i;
    DrawnScenario drawn = source.draw(k);
    ScenarioOutcome& o = outcomes[static_cast<std::size_t>(i)];
    o.index = k;
    o.metrics = simulate_flight_metrics(problem, gains, drawn.scenario);
    o.scenario = describe(drawn.scenario);
    o.drawn = std::move(drawn.record);
    std::lock_guard<std::mutex> lock(report_mutex);
    ++flown;
    if (on_flown) on_flown(flown, total);
  });
  return outcomes;
}

}  // namespace quadtune
