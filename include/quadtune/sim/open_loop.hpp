#pragma once
// Open-loop replay: fly a schedule of commanded rotor speeds instead of a controller.
// Each command row is held from its time until the next row's (zero-order hold); the plant is
// integrated across every control period with the command at the period's start.
#include <vector>

#include "quadtune/plant/integrator.hpp"
#include "quadtune/runtime/gains.hpp"

namespace quadtune {

struct RotorCommandSchedule {
  std::vector<double> time_s;                 // strictly increasing, first row at 0
  std::vector<Eigen::Vector4d> speed_radps;  // rotors 1..4

  // The row in force at time t (the last row with time <= t).
  const Eigen::Vector4d& at(double t) const;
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

OpenLoopTrace fly_open_loop(const PlantState<double>& initial_state,
                            const RotorCommandSchedule& commands, const FlightTiming& timing,
                            PlantIntegrator& integrator);

}  // namespace quadtune
