#pragma once
// The closed-loop flight: plant + the runtime controller + reference + scenario, under a
// zero-order hold. Written once for any scalar: the simulator flies it in double (RK4 or CVODE),
// the tuner in ceres::Jet (RK4). Per tick k at t = k dt:
//   measure the state (through the scenario's sensors, if any) -> controller.step(measurement,
//   reference(t)) -> rotor commands
//   observer(tick) records or accumulates
//   the scenario's disturbances at t and the commands are held while the plant is advanced by dt;
//   a scenario with actuator faults gives the plant of that tick its motor efficiencies at t
//   (docs/plant.md §5.4), passed to advance(x, input, t, dt, tick_plant)
//   a scenario with a command delay of d ticks (docs/plant.md §5.4) hands the plant the command of
//   tick k - d (before d ticks have passed, the initial rotor speeds)
// A crash (non-finite state, the ground, tilt or tracking error beyond the limits, or an integrator
// failure while advancing: IntegratorFailure) ends the flight early.
#include <cmath>
#include <deque>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "quadtune/plant/integrator.hpp"
#include "quadtune/plant/quadrotor_dynamics.hpp"
#include "quadtune/runtime/controller.hpp"
#include "quadtune/sim/open_loop.hpp"
#include "quadtune/sim/reference.hpp"
#include "quadtune/sim/scenario.hpp"
#include "quadtune/sim/sensors.hpp"

namespace quadtune {

// The flight computer's view of the state: Euler angles and their rates from the body rates,
// eta_dot = K(eta) w (paper eq. 4; plant/quadrotor_state.hpp).
template <typename T>
Measurement<T> measure(const PlantState<T>& x) {
  Measurement<T> y;
  y.position_W_m = position_W(x);
  y.velocity_W_mps = velocity_W(x);
  euler_attitude(Vec4<T>(quaternion_WB(x)), Vec3<T>(rates_B(x)), y.euler_rad, y.euler_rate_radps);
  return y;
}

struct CrashLimits {
  double max_tilt_rad = 1.4;          // body z more than 80 deg from vertical
  double max_tracking_error_m = 20.0;  // position (position mode) or altitude (attitude mode) error
  // The ground (docs/plant.md §6), if any: a flight whose centre of mass is below z = ground_z_m at a
  // tick ends there, crashed with the reason "ground".
  std::optional<double> ground_z_m;

  // The rules of validate(), which the problem file's format states too (io/problem_file.cc).
  static inline const Range kMaxTilt = Range::left_open(0.0, 3.14159);
  static inline const Range kMaxTrackingError = Range::left_open(0.0, 1e4);
  static inline const Range kGround = Range::closed(-1e4, 1e4);
  RuleCheck validate() const;
};

struct FlightOutcome {
  bool crashed = false;
  double crash_time_s = 0.0;
  std::string crash_reason;
  long ticks = 0;  // control ticks flown
};

// Where a flight starts (docs/plant.md §7): at rest below the reference's first sample, or on the
// reference itself, moving with it.
enum class FlightStart { at_rest, on_reference };

struct ClosedLoopSetup {
  const PlantModel* true_plant;
  const Scenario* scenario;
  const Reference* reference;
  FlightMode mode;
  FlightTiming timing;
  CrashLimits limits;
  FlightStart start = FlightStart::at_rest;
};

// The starting state (docs/plant.md §7).
//   at_rest: at the reference's initial position (altitude in attitude mode), level at the
//     reference yaw, at rest, the rotors at the true plant's hover speed.
//   on_reference: the state the reference's derivatives at t = 0 define. Position mode: the
//     position and velocity of the reference, the attitude and body rates of its flat outputs
//     (flat_attitude of a = p_ddot + g e3 with jerk, snap and the yaw's derivatives). Attitude
//     mode: the reference altitude and climb rate, its Euler angles, and the body rates of its
//     Euler rates (Omega = W(eta) eta_dot); no horizontal velocity. In both, four equal rotor speeds
//     give the true plant the thrust m |a| (attitude mode: m (g + z_ddot) / (cos phi cos theta)); the
//     torque of the reference's angular acceleration is left to the controller's first tick.
PlantState<double> initial_state(const ClosedLoopSetup& setup);

template <typename T>
struct Tick {
  long k;
  double t;
  const PlantState<T>& state;
  const ReferenceSample<T>& reference;
  const ControllerTelemetry<T>& telemetry;
};

// Why the flight ends at this tick, or null if it goes on. min_tilt_cos = cos(limits.max_tilt_rad).
template <typename T>
const char* crash_reason(const ClosedLoopSetup& setup, double min_tilt_cos, const PlantState<T>& x,
                         const ReferenceSample<T>& r) {
  using std::isfinite;
  for (int i = 0; i < kStateSize; ++i)
    if (!isfinite(x(i))) return "non-finite state";
  if (setup.limits.ground_z_m && x(state_index::p + 2) < T(*setup.limits.ground_z_m)) return "ground";
  const Mat3<T> R = rotation_WB<T>(quaternion_WB(x));
  if (R(2, 2) < T(min_tilt_cos)) return "tilt beyond the limit";
  T error2;
  if (setup.mode == FlightMode::position) {
    const Vec3<T> e = position_W(x) - r.value.template head<3>();
    error2 = e.squaredNorm();
  } else {
    const T e = x(2) - r.value(0);
    error2 = e * e;
  }
  const double limit = setup.limits.max_tracking_error_m;
  if (error2 > T(limit * limit)) return "tracking error beyond the limit";
  return nullptr;
}

// What a flight carries from one tick to the next besides the controller: the plant's state, the
// sensors' state and the commands on their way to the motors (docs/plant.md §5.4: d of them, the
// initial speeds first).
template <typename T>
struct ClosedLoopState {
  ClosedLoopState(const ClosedLoopSetup& setup, const PlantState<T>& x0)
      : x(x0),
        tick_plant(*setup.true_plant),
        sensed(*setup.scenario, setup.timing.period_s()),
        in_flight(static_cast<std::size_t>(setup.scenario->command_delay_ticks()), Vec4<T>(rotor_speeds(x0))),
        min_tilt_cos(std::cos(setup.limits.max_tilt_rad)),
        last_tick(setup.timing.ticks()),
        faults(setup.scenario->has_actuator_faults()) {}

  PlantState<T> x;
  PlantModel tick_plant;  // the true plant with this tick's motor efficiencies
  SensedMeasurement<T> sensed;
  std::deque<Vec4<T>> in_flight;
  double min_tilt_cos;  // cos(limits.max_tilt_rad)
  long last_tick;       // timing.ticks()
  bool faults;          // the scenario has actuator faults
};

// advance(x, input, t, dt, const PlantModel& tick_plant) integrates the plant (tick_plant is the
// true plant with this tick's motor efficiencies); advance(x, input, t, dt) may be given instead for
// scenarios without actuator faults. observe(const Tick<T>&) sees every tick.
//
// Tick k of the flight: returns false when the flight ends at it (crashed, or the last tick).
template <typename T, typename Advance, typename Observer>
bool closed_loop_tick(const ClosedLoopSetup& setup, long k, QuadrotorController<T>& controller, ClosedLoopState<T>& s,
                      Advance&& advance, Observer&& observe, FlightOutcome& outcome) {
  constexpr bool takes_plant =
      std::is_invocable_v<Advance&, PlantState<T>&, const PlantInput<T>&, double, double, const PlantModel&>;
  const double dt = setup.timing.period_s();
  const double t = static_cast<double>(k) * dt;
  const ReferenceSample<T> r = setup.reference->at(t).template cast<T>();
  if (const char* crash = crash_reason(setup, s.min_tilt_cos, s.x, r)) {
    outcome.crashed = true;
    outcome.crash_time_s = t;
    outcome.crash_reason = crash;
    return false;
  }
  PlantInput<T> input;
  input.rotor_speed_cmd_radps =
      controller.step(s.sensed.active() ? s.sensed.observe(k, measure<T>(s.x)) : measure<T>(s.x), r);
  if (!s.in_flight.empty()) {
    s.in_flight.push_back(input.rotor_speed_cmd_radps);
    input.rotor_speed_cmd_radps = s.in_flight.front();  // the command of tick k - d
    s.in_flight.pop_front();
  }
  observe(Tick<T>{k, t, s.x, r, controller.telemetry()});
  outcome.ticks = k;
  if (k == s.last_tick) return false;
  setup.scenario->apply(t, *setup.true_plant, s.x, input);
  try {
    if constexpr (takes_plant) {
      if (s.faults) s.tick_plant.motor_efficiency = setup.scenario->motor_efficiency(t, setup.true_plant->motor_efficiency);
      advance(s.x, input, t, dt, static_cast<const PlantModel&>(s.tick_plant));
    } else {
      advance(s.x, input, t, dt);
    }
  } catch (const IntegratorFailure& e) {  // the flight ends here, crashed; the run goes on
    outcome.crashed = true;
    outcome.crash_time_s = t;
    outcome.crash_reason = std::string("integrator failure: ") + e.what();
    return false;
  }
  return true;
}

// The whole flight from x0, tick by tick.
template <typename T, typename Advance, typename Observer>
FlightOutcome fly_closed_loop(const ClosedLoopSetup& setup, QuadrotorController<T>& controller, PlantState<T> x,
                              Advance&& advance, Observer&& observe) {
  constexpr bool takes_plant =
      std::is_invocable_v<Advance&, PlantState<T>&, const PlantInput<T>&, double, double, const PlantModel&>;
  if (!takes_plant && setup.scenario->has_actuator_faults())
    throw std::logic_error("fly_closed_loop: this scenario has actuator faults; advance must take the tick's plant");
  FlightOutcome outcome;
  ClosedLoopState<T> state(setup, x);
  for (long k = 0; closed_loop_tick(setup, k, controller, state, advance, observe, outcome); ++k) {
  }
  return outcome;
}

}  // namespace quadtune
