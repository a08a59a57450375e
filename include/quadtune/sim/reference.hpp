#pragma once
// Reference trajectories with analytic derivatives (docs/formats.md §2.2): value, rate and
// acceleration always; jerk and snap too for the smooth kinds (hold, sines, circle, figure-eight,
// minimum-snap waypoint segments, quintic CSV splines), whose samples are marked `flat`
// (reference_sample.hpp; docs/controller.md §7.2). Steps, rest-to-rest waypoint segments and cubic
// CSV splines are not smooth to snap (their jerk jumps); position mode flies them through the
// command filter (docs/controller.md §7.1).
// A Reference gives the four channels of flight_mode.hpp:
// [z, roll, pitch, yaw] in attitude mode, [x, y, z, yaw] in position mode.
//
// Two forms, both loaded by io/reference_json.hpp:
//   ChannelReference  one scalar Signal per channel (hold, smoothed step, sum of sines);
//   PathReference     position mode only: a 3-D Path in the world frame (z up) plus a yaw Signal.
// Signals and paths are plain values (std::variant): a new kind is one more struct with at(t).
#include <array>
#include <memory>
#include <utility>
#include <variant>
#include <vector>

#include <Eigen/Core>

#include "quadtune/runtime/reference_sample.hpp"

namespace quadtune {

class Reference {
 public:
  virtual ~Reference() = default;
  virtual ReferenceSample<double> at(double t) const = 0;  // all analytic
};

// One scalar channel at one instant.
struct ScalarSample {
  double value = 0.0;
  double rate = 0.0;
  double accel = 0.0;
  double jerk = 0.0;  // given by the flat kinds (hold, sines); 0 otherwise
  double snap = 0.0;
};

// The quintic smoothstep s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 with tau clamped to [0, 1]:
// s(0) = 0, s(1) = 1 and s' = s'' = 0 at both ends (continuous acceleration). Derivatives are
// with respect to tau.
ScalarSample smoothstep(double tau);

// ---- scalar signals ----------------------------------------------------------------------------

struct HoldSignal {  // r(t) = value
  double value = 0.0;
  ScalarSample at(double t) const;
};

struct StepSignal {  // r(t) = from + (to - from) s((t - start_s) / rise_time_s); rise_time_s > 0
  double from = 0.0;
  double to = 0.0;
  double start_s = 0.0;
  double rise_time_s = 1.0;
  ScalarSample at(double t) const;
};

struct SineTerm {
  double amplitude = 0.0;
  double frequency_radps = 1.0;
  double phase_rad = 0.0;
};

struct SinesSignal {  // r(t) = offset + sum_k A_k sin(w_k t + p_k)
  double offset = 0.0;
  std::vector<SineTerm> terms;
  ScalarSample at(double t) const;
};

using Signal = std::variant<HoldSignal, StepSignal, SinesSignal>;
ScalarSample evaluate(const Signal& signal, double t);
bool is_flat(const Signal& signal);  // analytic derivatives up to snap: hold, sines

// ---- 3-D paths (world frame, z up) -------------------------------------------------------------

struct PathSample {
  Eigen::Vector3d p_W_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_W_mps = Eigen::Vector3d::Zero();
  Eigen::Vector3d a_W_mps2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d j_W_mps3 = Eigen::Vector3d::Zero();  // given by the flat kinds (circle, figure-eight)
  Eigen::Vector3d s_W_mps4 = Eigen::Vector3d::Zero();
};

struct CirclePath {  // p = c + r (cos(w t + p0), sin(w t + p0), 0); w > 0 is counter-clockwise from above
  Eigen::Vector3d center_W_m = Eigen::Vector3d::Zero();
  double radius_m = 1.0;
  double angular_rate_radps = 1.0;
  double phase_rad = 0.0;
  PathSample at(double t) const;
};

struct FigureEightPath {  // p = c + (a sin(w t), (a/2) sin(2 w t), 0): a lemniscate of Gerono
  Eigen::Vector3d center_W_m = Eigen::Vector3d::Zero();
  double size_m = 1.0;
  double angular_rate_radps = 1.0;
  PathSample at(double t) const;
};

struct Waypoint {
  double time_s = 0.0;
  Eigen::Vector3d p_W_m = Eigen::Vector3d::Zero();
};

// Rest-to-rest quintic segments: between waypoints k and k+1,
//   p(t) = p_k + (p_k+1 - p_k) s((t - t_k) / (t_k+1 - t_k)),
// zero velocity and acceleration at every waypoint; the first point is held before t_0 and the
// last one after t_n. Needs at least 2 points with strictly increasing times (the reader checks).
struct WaypointPath {
  std::vector<Waypoint> points;
  PathSample at(double t) const;
};

// Minimum-snap segments through the same waypoints (Mellinger & Kumar 2011; docs/controller.md §7.3):
// per axis, one polynomial of degree 7 per segment,
//   p(t) = sum_i c_i tau^i,  tau = (t - t_k) / T_k,  T_k = t_k+1 - t_k,
// minimising J = sum_k integral over the segment of |p''''(t)|^2 dt subject to: every waypoint hit,
// velocity, acceleration and jerk zero at the first and the last waypoint (at rest, as the holds
// around them), and position, velocity, acceleration, jerk and snap continuous at every interior
// waypoint. For fixed segment times this is an equality-constrained QP, solved once through its KKT
// system (Eigen, sparse LU). Its minimiser is C6 at interior waypoints (the Euler-Lagrange
// condition p^(8) = 0 with free interior derivatives). The first point is held before t_0 and the
// last one after t_n (snap jumps there, jerk does not). Needs at least 2 points with strictly
// increasing times (std::invalid_argument otherwise).
class MinimumSnapPath {
 public:
  explicit MinimumSnapPath(std::vector<Waypoint> points);
  PathSample at(double t) const;
  // d^order p / dt^order at t (order 0..7) of the segment polynomials, inside [t_0, t_n]; at a
  // waypoint, of the segment starting there (the last one at t_n), or, with from_left, of the one
  // ending there (the first one at t_0).
  Eigen::Vector3d derivative(double t, int order, bool from_left = false) const;
  double snap_cost() const;  // J, summed over x, y and z [m^2/s^7]
  const std::vector<Waypoint>& points() const { return points_; }

 private:
  std::vector<Waypoint> points_;
  std::vector<double> times_;
  std::vector<Eigen::Matrix<double, 8, 3>> coefficients_;  // per segment, columns x, y, z, in tau
};

// A natural cubic spline through sampled positions (the CSV path): C2, so the acceleration is
// continuous; zero second derivative at both ends. The first sample is held before the first
// time and the last after the last time (velocity and acceleration then jump to zero).
class SplinePath {
 public:
  // At least 2 samples, strictly increasing times; otherwise std::invalid_argument.
  SplinePath(std::vector<double> time_s, std::vector<Eigen::Vector3d> p_W_m);
  PathSample at(double t) const;
  const std::vector<double>& time_s() const { return time_s_; }

 private:
  std::vector<double> time_s_;
  std::vector<Eigen::Vector3d> p_W_m_;
  std::vector<Eigen::Vector3d> second_derivative_;  // the spline's M_k at each knot
};

// A natural quintic interpolating spline through sampled positions (the CSV path with
// "interpolation": "quintic"; docs/controller.md §7.3, docs/formats.md §2.2): one quintic per
// interval, through the samples, with velocity, acceleration, jerk and snap continuous at every
// interior sample (C4), and the natural end conditions jerk = snap = 0 at both ends (the minimiser
// of the integral of |p'''|^2 among interpolants). Jerk and snap are the spline's own analytic
// derivatives, so the samples are flat. The unknowns are the velocity and acceleration at every
// sample (each interval a quintic Hermite polynomial of its end values, rates and accelerations);
// jerk and snap continuity give a banded linear system, solved by sparse LU. On smooth data with
// spacing h the error of derivative k is O(h^(6-k)) away from the ends (value h^6 ... snap h^2).
// Held before the first and after the last sample, as SplinePath.
class QuinticSplinePath {
 public:
  // At least 2 samples, strictly increasing times; otherwise std::invalid_argument.
  QuinticSplinePath(std::vector<double> time_s, std::vector<Eigen::Vector3d> p_W_m);
  PathSample at(double t) const;
  const std::vector<double>& time_s() const { return time_s_; }

 private:
  std::vector<double> time_s_;
  std::vector<Eigen::Vector3d> p_W_m_;
  std::vector<Eigen::Vector3d> rate_, accel_;  // the spline's velocity and acceleration at each sample
};

using Path = std::variant<CirclePath, FigureEightPath, WaypointPath, SplinePath, MinimumSnapPath, QuinticSplinePath>;
PathSample evaluate(const Path& path, double t);
// Analytic derivatives up to snap: circle, figure-eight, minimum-snap segments, quintic splines.
bool is_flat(const Path& path);

// ---- the two reference forms -------------------------------------------------------------------

// One signal per channel, in the mode's channel order (reference_channel_names()).
class ChannelReference final : public Reference {
 public:
  explicit ChannelReference(std::array<Signal, 4> channels);
  ReferenceSample<double> at(double t) const override;

 private:
  std::array<Signal, 4> channels_;
  bool flat_;  // every channel is flat
};

// Position mode: channels [x, y, z] from the path, yaw from its own signal.
class PathReference final : public Reference {
 public:
  PathReference(Path path, Signal yaw)
      : path_(std::move(path)), yaw_(std::move(yaw)), flat_(is_flat(path_) && is_flat(yaw_)) {}
  ReferenceSample<double> at(double t) const override;

 private:
  Path path_;
  Signal yaw_;
  bool flat_;
};

}  // namespace quadtune
