#pragma once
// Stability margins by simulation (validate --margins, docs/robust.md §4): over the first `count`
// scenarios of a validation, the range of loop gains (the plant's thrust and torque coefficients
// scaled together: the loop gain at the plant's input) and the largest extra command delay at which
// every requirement still holds, judged on those scenarios as on a whole set. Each edge is found by
// bisection, assuming that what holds at a gain holds at every gain between it and 1 (and at every
// shorter delay).
#include <atomic>
#include <functional>

#include <nlohmann/json.hpp>

#include "quadtune/workflow/validate.hpp"

namespace quadtune {

struct MarginOptions {
  int count = 20;                        // scenarios flown per trial
  double gain_min = 0.5, gain_max = 2.0;  // the parameter errors' limits on b and k (docs/plant.md §2.2)
  int steps = 6;                         // bisection halvings of each gain interval
  int max_delay_ticks = 32;
  static constexpr int kMaxSteps = 30, kMaxDelayTicks = 1000;
};

struct Margins {
  bool nominal_holds = false;  // every requirement holds on the scenarios as they are
  double gain_down = 1.0, gain_up = 1.0;  // the smallest and largest loop gain found to hold
  int delay_ticks = 0;                    // the largest extra command delay found to hold
  double delay_s = 0.0;
  int scenarios = 0;
  long trials = 0;  // sets of `scenarios` flights flown
};

// Bisection between `inside` (holds) and `outside`: returns `outside` when it holds, else the last
// point found to hold after `steps` halvings (within |outside - inside| / 2^steps of the edge).
double bisect_edge(double inside, double outside, int steps, const std::function<bool(double)>& holds);
// The largest d in [0, max] with holds(d), given holds(0) and holds monotone (binary search).
int largest_holding(int max, const std::function<bool(int)>& holds);

// Every requirement holds on the first `count` scenarios of the job flown with the loop gain scaled
// by `gain` and `extra_delay_ticks` more command delay (Scenario::with_loop_changes).
bool requirements_hold(const ValidationJob& job, int count, double gain, int extra_delay_ticks, int threads,
                       const std::atomic<int>* interrupt);
Margins measure_margins(const ValidationJob& job, const MarginOptions& options, int threads,
                        const std::atomic<int>* interrupt);
// What validation.json carries under "margins".
nlohmann::ordered_json margins_json(const Margins& margins, const MarginOptions& options);

}  // namespace quadtune
