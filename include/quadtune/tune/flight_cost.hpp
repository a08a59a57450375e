#pragma once
// The simulation as a cost (issue: tuning). One training flight gives a fixed-length residual
// vector r with  J_s = 1/2 ||r||^2  =
//     w_track   * 1/4 sum_c  MS_c / N_c        MS_c: mean of e_c^2 (ISE / T) or of t |e_c| (ITAE / T)
//   + w_effort  * 1/4 sum_c  ME_c / E_c        ME_c: mean of (u_c - u_hover,c)^2, virtual inputs as applied
//   + w_chatter * 1/4 sum_i  MSI_i / C         MSI_i: mean squared increment of rotor command i
//   + w_saturation * (fraction of ticks with a saturated rotor)
//   + w_crash * (1 + (T - t_crash) / T)        if the flight crashed (larger the earlier)
// Channels c are the mode's reference channels (z, roll, pitch, yaw or x, y, z, yaw). N_c, E_c, C
// are the normalisers: the starting gain set's values (floored), so each term starts at 1 and the
// weights say what an improvement is worth. Residuals are square roots of the terms' sums over
// windows of `window_ticks` ticks: few enough for Ceres, exact enough that 1/2 ||r||^2 = J_s.
// Written for any scalar: double for NLopt's values, ceres::Jet for exact gradients. Tuning
// always integrates with RK4 (the problem's substeps), so value and gradient are one function.
#include <array>
#include <vector>

#include "quadtune/sim/problem.hpp"
#include "quadtune/sim/closed_loop.hpp"
#include "quadtune/plant/rk4.hpp"
#include "quadtune/tune/search_space.hpp"

namespace quadtune {

enum class TrackingIntegral { ise, itae };

struct CostWeights {
  TrackingIntegral tracking = TrackingIntegral::ise;
  double track = 1.0;
  double effort = 0.1;
  double chatter = 0.1;
  double saturation = 1.0;
  double crash = 100.0;
  int window_ticks = 50;

  // The rules of validate(), which the problem file's format states too (io/tuning_json.cc).
  static inline const Range kWeight = Range::non_negative(1e6);  // track, effort, chatter, saturation
  static inline const Range kCrashWeight = Range::positive(1e9);
  static constexpr IntegerRange kWindowTicks{1, 100000};
  RuleCheck validate() const;
};

struct CostNormalisers {
  Eigen::Vector4d track = Eigen::Vector4d::Ones();
  Eigen::Vector4d effort = Eigen::Vector4d::Ones();
  double chatter = 1.0;
};

// The five terms of J_s (already weighted), for reports and the history.
struct CostTerms {
  double track = 0.0, effort = 0.0, chatter = 0.0, saturation = 0.0, crash = 0.0;
  double total() const { return track + effort + chatter + saturation + crash; }
  CostTerms& operator+=(const CostTerms& o);
  CostTerms scaled(double s) const;
};

// Raw (unnormalised) means of one flight: what the normalisers are made of.
struct FlightMeans {
  Eigen::Vector4d track = Eigen::Vector4d::Zero();
  Eigen::Vector4d effort = Eigen::Vector4d::Zero();
  double chatter = 0.0;
};

struct CostContext {
  const Problem* problem;
  const GainSet* base;  // structure, nominal vehicle, rate, the gains not searched
  CostWeights weights;
  CostNormalisers normalisers;

  long ticks() const { return problem->timing.ticks(); }
  int windows() const { return static_cast<int>((ticks() + 1 + weights.window_ticks - 1) / weights.window_ticks); }
  int residual_count() const { return 12 * windows() + 2; }
};

template <typename T>
struct FlightCost {
  std::vector<T> residuals;  // residual_count() entries, 1/2 ||r||^2 = terms.total()
  CostTerms terms;
  FlightMeans means;
  bool crashed = false;
  double crash_time_s = 0.0;
};

template <typename T>
FlightCost<T> flight_cost(const CostContext& ctx, const Scenario& scenario, const ControllerGains<T>& gains);

extern template FlightCost<double> flight_cost(const CostContext&, const Scenario&, const ControllerGains<double>&);

// Normalisers from the starting flights' means (averaged), each floored so a channel that starts
// near perfect does not dominate: 1 mm or 1 mrad of error, 1 % of m g or of I * 1 rad/s^2 of effort.
CostNormalisers normalisers_from(const std::vector<FlightMeans>& start, const VehicleParameters& nominal);

}  // namespace quadtune
