#include "quadtune/workflow/margins.hpp"

#include <algorithm>

#include "quadtune/io/scenario_json.hpp"
#include "quadtune/sim/monte_carlo.hpp"
#include "quadtune/workflow/interruption.hpp"

namespace quadtune {
namespace {

// A source's scenarios with the loop changed (Scenario::with_loop_changes).
class ChangedLoop final : public ScenarioSource {
 public:
  ChangedLoop(const ScenarioSource& base, double gain, int delay) : base_(base), gain_(gain), delay_(delay) {}
  int size() const override { return base_.size(); }
  DrawnScenario draw(int k) const override {
    DrawnScenario d = base_.draw(k);
    d.scenario = d.scenario.with_loop_changes(gain_, delay_);
    return d;
  }

 private:
  const ScenarioSource& base_;
  double gain_;
  int delay_;
};

}  // namespace

double bisect_edge(double inside, double outside, int steps, const std::function<bool(double)>& holds) {
  if (holds(outside)) return outside;
  for (int i = 0; i < steps; ++i) {
    const double middle = 0.5 * (inside + outside);
    (holds(middle) ? inside : outside) = middle;
  }
  return inside;
}

int largest_holding(int max, const std::function<bool(int)>& holds) {
  int lo = 0, hi = max;  // holds(lo); the answer is in [lo, hi]
  while (lo < hi) {
    const int middle = lo + (hi - lo + 1) / 2;
    if (holds(middle)) lo = middle;
    else hi = middle - 1;
  }
  return lo;
}

bool requirements_hold(const ValidationJob& job, int count, double gain, int extra_delay_ticks, int threads,
                       const std::atomic<int>* interrupt) {
  const ChangedLoop source(*job.source, gain, extra_delay_ticks);
  const auto outcomes = fly_scenarios(job.problem, job.gains, source, 0, count, std::max(threads, 1),
                                      [](const Scenario& s) { return scenario_to_json(s); },
                                      [interrupt](int, int) { throw_if_interrupted(interrupt); });
  // A trial of a few scenarios is judged on metrics and crashes, not on the evidence they give.
  return judge(outcomes, without_evidence(job.requirements), job.problem.mode, job.problem.timing.duration_s).passed();
}

Margins measure_margins(const ValidationJob& job, const MarginOptions& options, int threads,
                        const std::atomic<int>* interrupt) {
  Margins m;
  m.scenarios = std::min(options.count, job.count);
  const auto holds = [&](double gain, int delay) {
    ++m.trials;
    return requirements_hold(job, m.scenarios, gain, delay, threads, interrupt);
  };
  m.nominal_holds = holds(1.0, 0);
  if (!m.nominal_holds) return m;  // no margin: the requirements fail as it is
  m.gain_up = bisect_edge(1.0, options.gain_max, options.steps, [&](double g) { return holds(g, 0); });
  m.gain_down = bisect_edge(1.0, options.gain_min, options.steps, [&](double g) { return holds(g, 0); });
  m.delay_ticks = largest_holding(options.max_delay_ticks, [&](int d) { return holds(1.0, d); });
  m.delay_s = m.delay_ticks / job.gains.control_rate_hz;
  return m;
}

nlohmann::ordered_json margins_json(const Margins& m, const MarginOptions& o) {
  nlohmann::ordered_json j;
  j["scenarios"] = m.scenarios;
  j["nominal_holds"] = m.nominal_holds;
  j["loop_gain"] = {{"down", m.gain_down}, {"up", m.gain_up}, {"searched", {o.gain_min, o.gain_max}},
                    {"steps", o.steps}};
  j["delay"] = {{"ticks", m.delay_ticks}, {"seconds", m.delay_s}, {"searched_ticks", o.max_delay_ticks}};
  j["trials"] = m.trials;
  return j;
}

}  // namespace quadtune
