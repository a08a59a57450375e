#pragma once
// The definition of flight_cost<T>, included by the translation units that instantiate it
// (one per scalar type, so the Jet instantiations compile in parallel). The cost is defined in
// flight_cost.hpp and docs/cost.md; here it is computed in four steps: the coefficients that turn
// a window's sums into residuals, the sums gathered tick by tick, the residuals closed window by
// window, and the terms and means read back from the residuals.
#include <cmath>
#include <type_traits>

#include "quadtune/tune/flight_cost.hpp"

namespace quadtune {

namespace flight_cost_detail {

// Coefficients that turn a window's sum into a residual: J_term = 1/2 r^2, r^2 = coefficient * sum.
struct ResidualCoefficients {
  Eigen::Vector4d track, effort;
  double chatter = 0.0;
  long total_ticks = 0;   // ticks flown, the initial one included
  double duration = 0.0;  // s: total_ticks * dt
  double chatter_count() const { return 4.0 * static_cast<double>(total_ticks - 1); }  // rotor increments
};

inline ResidualCoefficients residual_coefficients(const CostContext& ctx) {
  const CostWeights& w = ctx.weights;
  const CostNormalisers& n = ctx.normalisers;
  ResidualCoefficients k;
  k.total_ticks = ctx.ticks() + 1;
  k.duration = static_cast<double>(k.total_ticks) * ctx.problem->timing.period_s();
  for (int c = 0; c < 4; ++c) {
    k.track(c) = 2.0 * w.track / (4.0 * k.duration * n.track(c));
    k.effort(c) = 2.0 * w.effort / (4.0 * k.duration * n.effort(c));
  }
  k.chatter = 2.0 * w.chatter / (k.chatter_count() * n.chatter);
  return k;
}

// The tracking errors of the mode's reference channels (z, roll, pitch, yaw or x, y, z, yaw).
template <typename T>
Eigen::Matrix<T, 4, 1> tracking_errors(FlightMode mode, const ControllerTelemetry<T>& tm) {
  Eigen::Matrix<T, 4, 1> e;
  if (mode == FlightMode::attitude) {
    for (int c = 0; c < 4; ++c) e(c) = tm.channel[static_cast<std::size_t>(c)].error;
  } else {
    e << tm.horizontal_error(0), tm.horizontal_error(1), tm.channel[0].error, tm.channel[3].error;
  }
  return e;
}

template <typename T>
double value_of(const T& x) {
  if constexpr (std::is_same_v<T, double>) return x;
  else if constexpr (std::is_same_v<T, float>) return static_cast<double>(x);
  else return x.a;
}

// The sums of one window, tick by tick, and the residuals they close into (12 per window:
// track, effort, chatter of each channel).
template <typename T>
class WindowSums {
 public:
  using Vec4 = Eigen::Matrix<T, 4, 1>;

  WindowSums(const CostContext& ctx, const ResidualCoefficients& k, std::vector<T>& residuals)
      : weights_(ctx.weights),
        dt_(ctx.problem->timing.period_s()),
        hover_(ctx.base->nominal.weight_N(), 0.0, 0.0, 0.0),
        k_(k),
        residuals_(residuals) {}

  void add(const Tick<T>& tick, const Vec4& e) {
    using std::sqrt;
    const ControllerTelemetry<T>& tm = tick.telemetry;
    const double itae_eps = 1e-6;  // |e| ~ sqrt(e^2 + eps^2): smooth at e = 0 for the derivatives
    for (int c = 0; c < 4; ++c) {
      if (weights_.tracking == TrackingIntegral::ise) {
        track_(c) += e(c) * e(c) * T(dt_);
      } else {
        track_(c) += T(tick.t * dt_) * sqrt(e(c) * e(c) + T(itae_eps * itae_eps));
      }
      const T du = tm.virtual_input_applied(c) - T(hover_(c));
      effort_(c) += du * du * T(dt_);
      if (tick.k > 0) {
        const T dc = tm.rotor_speed_cmd_radps(c) - last_cmd_(c);
        chatter_(c) += dc * dc;
      }
    }
    last_cmd_ = tm.rotor_speed_cmd_radps;
    if (tm.saturated_rotors > 0) ++saturated_ticks_;
    if ((tick.k + 1) % weights_.window_ticks == 0) close();
  }

  void close() {
    for (int c = 0; c < 4; ++c) {
      const std::size_t base = static_cast<std::size_t>(12 * window_ + 3 * c);
      residuals_[base] = residual(track_(c), k_.track(c));
      residuals_[base + 1] = residual(effort_(c), k_.effort(c));
      residuals_[base + 2] = residual(chatter_(c), k_.chatter);
    }
    track_.setZero();
    effort_.setZero();
    chatter_.setZero();
    ++window_;
  }

  int windows_closed() const { return window_; }
  long saturated_ticks() const { return saturated_ticks_; }

 private:
  static T residual(const T& sum, double coefficient) {
    using std::sqrt;
    return sum > T(0.0) ? T(sqrt(sum * T(coefficient))) : T(0.0);  // sqrt'(0) is infinite
  }

  const CostWeights& weights_;
  double dt_;
  Eigen::Vector4d hover_;
  const ResidualCoefficients& k_;
  std::vector<T>& residuals_;
  Vec4 track_ = Vec4::Zero(), effort_ = Vec4::Zero(), chatter_ = Vec4::Zero(), last_cmd_ = Vec4::Zero();
  long saturated_ticks_ = 0;
  int window_ = 0;
};

// The track, effort and chatter terms and the raw means, read back from the residuals.
template <typename T>
void add_window_terms(const ResidualCoefficients& k, int windows, FlightCost<T>& out) {
  for (int wi = 0; wi < windows; ++wi) {
    for (int c = 0; c < 4; ++c) {
      const std::size_t base = static_cast<std::size_t>(12 * wi + 3 * c);
      const double rt = value_of(out.residuals[base]), re = value_of(out.residuals[base + 1]),
                   rc = value_of(out.residuals[base + 2]);
      out.terms.track += 0.5 * rt * rt;
      out.terms.effort += 0.5 * re * re;
      out.terms.chatter += 0.5 * rc * rc;
      out.means.track(c) += rt * rt / k.track(c) / k.duration;  // r^2 = coefficient * sum
      out.means.effort(c) += re * re / k.effort(c) / k.duration;
      out.means.chatter += rc * rc / k.chatter / k.chatter_count();
    }
  }
}

// The last two residuals: the saturated fraction of the flight and the crash penalty.
template <typename T>
void add_saturation_and_crash(const CostContext& ctx, const ResidualCoefficients& k, long saturated_ticks,
                              const FlightOutcome& outcome, FlightCost<T>& out) {
  const CostWeights& w = ctx.weights;
  const std::size_t sat_index = static_cast<std::size_t>(12 * ctx.windows());
  const double saturation = w.saturation * static_cast<double>(saturated_ticks) / static_cast<double>(k.total_ticks);
  out.residuals[sat_index] = T(std::sqrt(2.0 * saturation));
  out.terms.saturation = saturation;
  out.crashed = outcome.crashed;
  out.crash_time_s = outcome.crash_time_s;
  if (outcome.crashed) {
    const double penalty = w.crash * (1.0 + (k.duration - outcome.crash_time_s) / k.duration);
    out.residuals[sat_index + 1] = T(std::sqrt(2.0 * penalty));
    out.terms.crash = penalty;
  }
}

}  // namespace flight_cost_detail

template <typename T>
FlightCost<T> flight_cost(const CostContext& ctx, const Scenario& scenario, const ControllerGains<T>& gains) {
  using namespace flight_cost_detail;
  const Problem& problem = *ctx.problem;
  const PlantModel plant = scenario.true_plant(PlantModel::from_airframe(problem.airframe));
  ClosedLoopSetup setup{&plant, &scenario, problem.reference.get(), ctx.base->mode, problem.timing, problem.limits,
                        problem.start};
  QuadrotorController<T> controller(*ctx.base, gains);
  const int substeps = problem.integrator.rk4_substeps;
  const ResidualCoefficients k = residual_coefficients(ctx);

  FlightCost<T> out;
  out.residuals.assign(static_cast<std::size_t>(ctx.residual_count()), T(0.0));
  WindowSums<T> sums(ctx, k, out.residuals);
  const FlightOutcome outcome = fly_closed_loop<T>(
      setup, controller, initial_state(setup).template cast<T>(),
      [&](PlantState<T>& x, const PlantInput<T>& u, double, double h, const PlantModel& tick_plant) {
        rk4_advance(tick_plant, x, u, h, substeps);
      },
      [&](const Tick<T>& tick) { sums.add(tick, tracking_errors(setup.mode, tick.telemetry)); });
  if (sums.windows_closed() < ctx.windows()) sums.close();  // the last, partial window (or the crash)

  add_window_terms(k, ctx.windows(), out);
  add_saturation_and_crash(ctx, k, sums.saturated_ticks(), outcome, out);
  return out;
}

}  // namespace quadtune
