#pragma once
// Open-loop replay: fly a schedule of commanded rotor speeds instead of a controller
// (docs/formats.md §10.2). Row i takes effect at control tick first_tick(time_s[i], rate) and is
// held until the next row's tick (zero-order hold); the plant is integrated across every control
// period with the command in force at the period's start. The flight ends at its last tick: the
// command in force there is recorded but not flown.
#include <functional>
#include <vector>

#include "quadtune/plant/integrator.hpp"
#include "quadtune/runtime/gains.hpp"

namespace quadtune {

// A row's time t is on the control grid of `rate` when t * rate is within kTickTolerance periods of
// a whole number k (decimal times written with 10 significant digits stay on it); the row then
// takes effect at tick k, whether logged a little early or late. The rotor-command loader refuses
// rows off the grid (io/csv.hpp); a schedule built in code may have them, and each then takes
// effect at the first tick after its time.
inline constexpr double kTickTolerance = 1e-3;
bool on_control_grid(double time_s, double rate_hz);
long first_tick(double time_s, double rate_hz);  // ceil(t * rate - kTickTolerance)

struct RotorCommandSchedule {
  std::vector<double> time_s;                 // strictly increasing, first row at 0
  std::vector<Eigen::Vector4d> speed_radps;  // rotors 1..4

  // The row in force at control tick k of `rate_hz` (the last row whose first_tick is <= k).
  const Eigen::Vector4d& at_tick(long k, double rate_hz) const;
  double end_time_s() const { return time_s.empty() ? 0.0 : time_s.back(); }
};

struct FlightTiming {
  double control_rate_hz = 1000.0;
  double duration_s = 10.0;
  long ticks() const;  // round(duration * rate)
  double period_s() const { return 1.0 / control_rate_hz; }

  // The rules of validate() (control_rate_hz in kControlRateRangeHz), which the problem file's
  // format states too (io/problem_file.cc).
  static inline const Range kDuration = Range::left_open(0.0, 3600.0);
  RuleCheck validate() const;
};

// The recorded flight: sample k is the state at t_k = k / rate and the command held over [t_k, t_k+1).
struct OpenLoopTrace {
  std::vector<double> time_s;
  std::vector<PlantState<double>> state;
  std::vector<Eigen::Vector4d> command_radps;
};

// Called for each sample k = 0 .. ticks(): t_k, the state at t_k and the command held over
// [t_k, t_k+1) (at the last sample: the command in force at the end, not flown).
using OpenLoopSample = std::function<void(double t, const PlantState<double>& x, const Eigen::Vector4d& cmd)>;

// Flies the schedule and hands every sample to `sample` as it is
// reached: nothing of the flight is kept. Returns the final state. A non-finite state is a
// std::runtime_error.
PlantState<double> fly_open_loop(const PlantState<double>& initial_state, const RotorCommandSchedule& commands,
                                 const FlightTiming& timing, PlantIntegrator& integrator,
                                 const OpenLoopSample& sample);

// The same flight with every sample kept.
OpenLoopTrace fly_open_loop(const PlantState<double>& initial_state,
                            const RotorCommandSchedule& commands, const FlightTiming& timing,
                            PlantIntegrator& integrator);

}  // namespace quadtune
