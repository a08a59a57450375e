#include "quadtune/sim/open_loop.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace quadtune {

const Eigen::Vector4d& RotorCommandSchedule::at(double t) const {
  if (time_s.empty()) throw std::logic_error("empty rotor command schedule");
  // Small tolerance so a row at t = k / rate is in force at tick k despite rounding of k * period.
  const auto it = std::upper_bound(time_s.begin(), time_s.end(), t + 1e-9);
  const auto index = static_cast<std::size_t>(std::max<std::ptrdiff_t>(0, (it - time_s.begin()) - 1));
  return speed_radps[index];
}

long FlightTiming::ticks() const { return std::lround(duration_s * control_rate_hz); }

RuleCheck FlightTiming::validate() const {
  if (auto v = check_number("control_rate_hz", control_rate_hz, kControlRateRangeHz)) return v;
  return check_number("duration_s", duration_s, kDuration);
}

OpenLoopTrace fly_open_loop(const PlantState<double>& initial_state,
                            const RotorCommandSchedule& commands, const FlightTiming& timing,
                            PlantIntegrator& integrator) {
  OpenLoopTrace trace;
  const long n = timing.ticks();
  const double dt = timing.period_s();
  trace.time_s.reserve(static_cast<std::size_t>(n) + 1);
  trace.state.reserve(static_cast<std::size_t>(n) + 1);
  trace.command_radps.reserve(static_cast<std::size_t>(n) + 1);
  PlantState<double> x = initial_state;
  PlantInput<double> input;
  for (long k = 0; k <= n; ++k) {
    const double t = static_cast<double>(k) * dt;
    input.rotor_speed_cmd_radps = commands.at(t);
    trace.time_s.push_back(t);
    trace.state.push_back(x);
    trace.command_radps.push_back(input.rotor_speed_cmd_radps);
    if (k == n) break;
    integrator.advance(x, input, t, dt);
    if (!x.allFinite()) throw std::runtime_error("the plant state became non-finite at t = " + std::to_string(t));
  }
  return trace;
}

}  // namespace quadtune
