#include "quadtune/sim/open_loop.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "quadtune/core/strict_json.hpp"

namespace quadtune {

bool on_control_grid(double time_s, double rate_hz) {
  const double ticks = time_s * rate_hz;
  return std::abs(ticks - std::nearbyint(ticks)) <= kTickTolerance;
}

long first_tick(double time_s, double rate_hz) { return std::lround(std::ceil(time_s * rate_hz - kTickTolerance)); }

const Eigen::Vector4d& RotorCommandSchedule::at_tick(long k, double rate_hz) const {
  if (time_s.empty() || time_s.size() != speed_radps.size()) throw std::logic_error("empty rotor command schedule");
  std::size_t row = 0;
  while (row + 1 < time_s.size() && first_tick(time_s[row + 1], rate_hz) <= k) ++row;
  return speed_radps[row];
}

long FlightTiming::ticks() const { return std::lround(duration_s * control_rate_hz); }

RuleCheck FlightTiming::validate() const {
  if (auto v = check_number("control_rate_hz", control_rate_hz, kControlRateRangeHz)) return v;
  if (auto v = check_number("duration_s", duration_s, kDuration)) return v;
  // A flight of no tick is no flight: it would pass every requirement and cost nothing.
  if (ticks() < 1)
    return RuleViolation{"duration_s", "value " + describe_value(duration_s) + " is shorter than one control period (" +
                                           describe_value(period_s()) + " s at " + describe_value(control_rate_hz) +
                                           " Hz): the flight would have no tick"};
  return std::nullopt;
}

PlantState<double> fly_open_loop(const PlantState<double>& initial_state, const RotorCommandSchedule& commands,
                                 const FlightTiming& timing, PlantIntegrator& integrator,
                                 const OpenLoopSample& sample) {
  if (commands.time_s.empty() || commands.time_s.size() != commands.speed_radps.size())
    throw std::logic_error("fly_open_loop: empty rotor command schedule");
  const long n = timing.ticks();
  const double dt = timing.period_s();
  PlantState<double> x = initial_state;
  PlantInput<double> input;
  std::size_t row = 0;  // the row in force: the last with tick <= k
  for (long k = 0; k <= n; ++k) {
    const double t = static_cast<double>(k) * dt;
    while (row + 1 < commands.time_s.size() && first_tick(commands.time_s[row + 1], timing.control_rate_hz) <= k) ++row;
    input.rotor_speed_cmd_radps = commands.speed_radps[row];
    sample(t, x, input.rotor_speed_cmd_radps);
    if (k == n) break;
    integrator.advance(x, input, t, dt);
    if (!x.allFinite()) throw std::runtime_error("the plant state became non-finite at t = " + std::to_string(t));
  }
  return x;
}

OpenLoopTrace fly_open_loop(const PlantState<double>& initial_state, const RotorCommandSchedule& commands,
                            const FlightTiming& timing, PlantIntegrator& integrator) {
  OpenLoopTrace trace;
  const auto n = static_cast<std::size_t>(std::max(0L, timing.ticks()) + 1);
  trace.time_s.reserve(n);
  trace.state.reserve(n);
  trace.command_radps.reserve(n);
  fly_open_loop(initial_state, commands, timing, integrator,
                [&](double t, const PlantState<double>& x, const Eigen::Vector4d& cmd) {
                  trace.time_s.push_back(t);
                  trace.state.push_back(x);
                  trace.command_radps.push_back(cmd);
                });
  return trace;
}

}  // namespace quadtune
