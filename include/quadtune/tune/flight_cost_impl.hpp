#pragma once
// The definition of flight_cost<T>, included by the translation units that instantiate it
// (one per scalar type, so the Jet instantiations compile in parallel).
#include <cmath>

#include "quadtune/tune/flight_cost.hpp"

namespace quadtune {

template <typename T>
FlightCost<T> flight_cost(const CostContext& ctx, const Scenario& scenario, const ControllerGains<T>& gains) {
  using std::sqrt;
  const Problem& problem = *ctx.problem;
  const CostWeights& w = ctx.weights;
  const CostNormalisers& n = ctx.normalisers;
  const PlantModel plant = scenario.true_plant(PlantModel::from_airframe(problem.airframe));
  ClosedLoopSetup setup{&plant, &scenario, problem.reference.get(), ctx.base->mode, problem.timing, problem.limits};
  QuadrotorController<T> controller(*ctx.base, gains);
  const int substeps = problem.integrator.rk4_substeps;
  const double dt = problem.timing.period_s();
  const long total_ticks = ctx.ticks() + 1;
  const double duration = static_cast<double>(total_ticks) * dt;
  const Eigen::Vector4d hover(ctx.base->nominal.weight_N(), 0.0, 0.0, 0.0);
  const double itae_eps = 1e-6;  // |e| ~ sqrt(e^2 + eps^2): smooth at e = 0 for the derivatives

  // Coefficients that turn a window's sum into a residual: J_term = 1/2 r^2.
  Eigen::Vector4d c_track, c_effort;
  for (int c = 0; c < 4; ++c) {
    c_track(c) = 2.0 * w.track / (4.0 * duration * n.track(c));
    c_effort(c) = 2.0 * w.effort / (4.0 * duration * n.effort(c));
  }
  const double c_chatter = 2.0 * w.chatter / (4.0 * static_cast<double>(total_ticks - 1) * n.chatter);

  FlightCost<T> out;
  out.residuals.assign(static_cast<std::size_t>(ctx.residual_count()), T(0.0));
  Eigen::Matrix<T, 4, 1> sum_track = Eigen::Matrix<T, 4, 1>::Zero(), sum_effort = sum_track, sum_chatter = sum_track;
  Eigen::Matrix<T, 4, 1> last_cmd = Eigen::Matrix<T, 4, 1>::Zero();
  long saturated_ticks = 0;
  int window = 0;
  auto residual = [](const T& sum, double coefficient) {
    return sum > T(0.0) ? T(sqrt(sum * T(coefficient))) : T(0.0);  // sqrt'(0) is infinite
  };
  auto close_window = [&] {
    for (int c = 0; c < 4; ++c) {
      const std::size_t base = static_cast<std::size_t>(12 * window + 3 * c);
      out.residuals[base] = residual(sum_track(c), c_track(c));
      out.residuals[base + 1] = residual(sum_effort(c), c_effort(c));
      out.residuals[base + 2] = residual(sum_chatter(c), c_chatter);
    }
    sum_track.setZero();
    sum_effort.setZero();
    sum_chatter.setZero();
    ++window;
  };

  const FlightOutcome outcome = fly_closed_loop<T>(
      setup, controller, initial_state(setup).template cast<T>(),
      [&](PlantState<T>& x, const PlantInput<T>& u, double, double h, const PlantModel& tick_plant) {
        rk4_advance(tick_plant, x, u, h, substeps);
      },
      [&](const Tick<T>& tick) {
        const ControllerTelemetry<T>& tm = tick.telemetry;
        Eigen::Matrix<T, 4, 1> e;
        if (setup.mode == FlightMode::attitude) {
          for (int c = 0; c < 4; ++c) e(c) = tm.channel[static_cast<std::size_t>(c)].error;
        } else {
          e << tm.horizontal_error(0), tm.horizontal_error(1), tm.channel[0].error, tm.channel[3].error;
        }
        for (int c = 0; c < 4; ++c) {
          if (w.tracking == TrackingIntegral::ise) {
            sum_track(c) += e(c) * e(c) * T(dt);
          } else {
            sum_track(c) += T(tick.t * dt) * sqrt(e(c) * e(c) + T(itae_eps * itae_eps));
          }
          const T du = tm.virtual_input_applied(c) - T(hover(c));
          sum_effort(c) += du * du * T(dt);
          if (tick.k > 0) {
            const T dc = tm.rotor_speed_cmd_radps(c) - last_cmd(c);
            sum_chatter(c) += dc * dc;
          }
        }
        last_cmd = tm.rotor_speed_cmd_radps;
        if (tm.saturated_rotors > 0) ++saturated_ticks;
        if ((tick.k + 1) % w.window_ticks == 0) close_window();
      });
  if (window < ctx.windows()) close_window();  // the last, partial window (or the crash)

  // Terms and raw means from the residuals.
  for (int wi = 0; wi < ctx.windows(); ++wi) {
    for (int c = 0; c < 4; ++c) {
      const std::size_t base = static_cast<std::size_t>(12 * wi + 3 * c);
      auto value = [&](std::size_t i) {
        const T& r = out.residuals[i];
        if constexpr (std::is_same_v<T, double>) return r;
        else if constexpr (std::is_same_v<T, float>) return static_cast<double>(r);
        else return r.a;
      };
      const double rt = value(base), re = value(base + 1), rc = value(base + 2);
      out.terms.track += 0.5 * rt * rt;
      out.terms.effort += 0.5 * re * re;
      out.terms.chatter += 0.5 * rc * rc;
      out.means.track(c) += rt * rt / c_track(c) / duration;  // r^2 = coefficient * sum
      out.means.effort(c) += re * re / c_effort(c) / duration;
      out.means.chatter += rc * rc / c_chatter / (4.0 * static_cast<double>(total_ticks - 1));
    }
  }
  const std::size_t sat_index = static_cast<std::size_t>(12 * ctx.windows());
  const double saturation = w.saturation * static_cast<double>(saturated_ticks) / static_cast<double>(total_ticks);
  out.residuals[sat_index] = T(std::sqrt(2.0 * saturation));
  out.terms.saturation = saturation;
  out.crashed = outcome.crashed;
  out.crash_time_s = outcome.crash_time_s;
  if (outcome.crashed) {
    const double penalty = w.crash * (1.0 + (duration - outcome.crash_time_s) / duration);
    out.residuals[sat_index + 1] = T(std::sqrt(2.0 * penalty));
    out.terms.crash = penalty;
  }
  return out;
}

}  // namespace quadtune
