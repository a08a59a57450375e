#include "quadtune/sim/reference.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace quadtune {

ScalarSample smoothstep(double tau) {
  if (tau <= 0.0) return {0.0, 0.0, 0.0};
  if (tau >= 1.0) return {1.0, 0.0, 0.0};
  const double t2 = tau * tau, t3 = t2 * tau;
  // s = 10 t^3 - 15 t^4 + 6 t^5, s' = 30 t^2 (1 - t)^2, s'' = 60 t (1 - t)(1 - 2 t)
  return {t3 * (10.0 + tau * (-15.0 + 6.0 * tau)), 30.0 * t2 * (1.0 - tau) * (1.0 - tau),
          60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau)};
}

ScalarSample HoldSignal::at(double) const { return {value, 0.0, 0.0, 0.0, 0.0}; }

ScalarSample StepSignal::at(double t) const {
  // r = a + (b - a) s(tau), tau = (t - t0) / T: chain rule gives r' = (b - a) s' / T, r'' = (b - a) s'' / T^2
  const ScalarSample s = smoothstep((t - start_s) / rise_time_s);
  const double jump = to - from;
  return {from + jump * s.value, jump * s.rate / rise_time_s, jump * s.accel / (rise_time_s * rise_time_s)};
}

ScalarSample SinesSignal::at(double t) const {
  // r = c + sum A sin(w t + p), r' = sum A w cos(.), r'' = -sum A w^2 sin(.),
  // r''' = -sum A w^3 cos(.), r'''' = sum A w^4 sin(.)
  ScalarSample r{offset, 0.0, 0.0, 0.0, 0.0};
  for (const SineTerm& k : terms) {
    const double angle = k.frequency_radps * t + k.phase_rad;
    const double s = std::sin(angle), c = std::cos(angle), w = k.frequency_radps;
    r.value += k.amplitude * s;
    r.rate += k.amplitude * w * c;
    r.accel -= k.amplitude * w * w * s;
    r.jerk -= k.amplitude * w * w * w * c;
    r.snap += k.amplitude * w * w * w * w * s;
  }
  return r;
}

ScalarSample evaluate(const Signal& signal, double t) {
  return std::visit([t](const auto& s) { return s.at(t); }, signal);
}

bool is_flat(const Signal& signal) { return !std::holds_alternative<StepSignal>(signal); }

PathSample CirclePath::at(double t) const {
  // theta = w t + p: p = c + r (cos, sin, 0), v = r w (-sin, cos, 0), a = -r w^2 (cos, sin, 0),
  // jerk = r w^3 (sin, -cos, 0), snap = r w^4 (cos, sin, 0)
  const double theta = angular_rate_radps * t + phase_rad;
  const double c = std::cos(theta), s = std::sin(theta), w = angular_rate_radps;
  PathSample out;
  out.p_W_m = center_W_m + radius_m * Eigen::Vector3d(c, s, 0.0);
  out.v_W_mps = radius_m * w * Eigen::Vector3d(-s, c, 0.0);
  out.a_W_mps2 = -radius_m * w * w * Eigen::Vector3d(c, s, 0.0);
  out.j_W_mps3 = radius_m * w * w * w * Eigen::Vector3d(s, -c, 0.0);
  out.s_W_mps4 = radius_m * w * w * w * w * Eigen::Vector3d(c, s, 0.0);
  return out;
}

PathSample FigureEightPath::at(double t) const {
  // x = a sin(w t), y = (a/2) sin(2 w t): vx = a w cos(w t), vy = a w cos(2 w t),
  // ax = -a w^2 sin(w t), ay = -2 a w^2 sin(2 w t), jx = -a w^3 cos(w t), jy = -4 a w^3 cos(2 w t),
  // sx = a w^4 sin(w t), sy = 8 a w^4 sin(2 w t)
  const double w = angular_rate_radps, a = size_m, w2 = w * w, w3 = w2 * w, w4 = w3 * w;
  const double s1 = std::sin(w * t), c1 = std::cos(w * t), s2 = std::sin(2.0 * w * t), c2 = std::cos(2.0 * w * t);
  PathSample out;
  out.p_W_m = center_W_m + Eigen::Vector3d(a * s1, 0.5 * a * s2, 0.0);
  out.v_W_mps = Eigen::Vector3d(a * w * c1, a * w * c2, 0.0);
  out.a_W_mps2 = Eigen::Vector3d(-a * w2 * s1, -2.0 * a * w2 * s2, 0.0);
  out.j_W_mps3 = Eigen::Vector3d(-a * w3 * c1, -4.0 * a * w3 * c2, 0.0);
  out.s_W_mps4 = Eigen::Vector3d(a * w4 * s1, 8.0 * a * w4 * s2, 0.0);
  return out;
}

PathSample WaypointPath::at(double t) const {
  PathSample out;
  if (t <= points.front().time_s) {
    out.p_W_m = points.front().p_W_m;
    return out;
  }
  if (t >= points.back().time_s) {
    out.p_W_m = points.back().p_W_m;
    return out;
  }
  // The segment [t_k, t_k+1) holding t.
  const auto next = std::upper_bound(points.begin(), points.end(), t,
                                     [](double time, const Waypoint& w) { return time < w.time_s; });
  const Waypoint& b = *next;
  const Waypoint& a = *(next - 1);
  const double T = b.time_s - a.time_s;
  const ScalarSample s = smoothstep((t - a.time_s) / T);
  const Eigen::Vector3d jump = b.p_W_m - a.p_W_m;
  out.p_W_m = a.p_W_m + s.value * jump;
  out.v_W_mps = (s.rate / T) * jump;
  out.a_W_mps2 = (s.accel / (T * T)) * jump;
  return out;
}

SplinePath::SplinePath(std::vector<double> time_s, std::vector<Eigen::Vector3d> p_W_m)
    : time_s_(std::move(time_s)), p_W_m_(std::move(p_W_m)) {
  const std::size_t n = time_s_.size();
  if (n < 2 || p_W_m_.size() != n) throw std::invalid_argument("SplinePath: needs at least 2 samples");
  for (std::size_t k = 1; k < n; ++k)
    if (!(time_s_[k] > time_s_[k - 1])) throw std::invalid_argument("SplinePath: times must increase strictly");

  // Natural cubic spline: M_0 = M_n-1 = 0 and, for each interior knot k (h_k = t_k+1 - t_k),
  //   h_k-1 M_k-1 + 2 (h_k-1 + h_k) M_k + h_k M_k+1 = 6 ((p_k+1 - p_k) / h_k - (p_k - p_k-1) / h_k-1),
  // a tridiagonal system solved by the Thomas algorithm (the matrix is shared by x, y and z).
  second_derivative_.assign(n, Eigen::Vector3d::Zero());
  if (n == 2) return;
  std::vector<double> diag(n, 1.0), upper(n, 0.0);
  std::vector<Eigen::Vector3d> rhs(n, Eigen::Vector3d::Zero());
  for (std::size_t k = 1; k + 1 < n; ++k) {
    const double h0 = time_s_[k] - time_s_[k - 1], h1 = time_s_[k + 1] - time_s_[k];
    const double lower = k == 1 ? 0.0 : h0;  // M_0 = 0 drops out of the first row
    const Eigen::Vector3d r = 6.0 * ((p_W_m_[k + 1] - p_W_m_[k]) / h1 - (p_W_m_[k] - p_W_m_[k - 1]) / h0);
    // Forward elimination of the sub-diagonal against row k-1.
    const double factor = k == 1 ? 0.0 : lower / diag[k - 1];
    diag[k] = 2.0 * (h0 + h1) - factor * upper[k - 1];
    upper[k] = k + 2 < n ? h1 : 0.0;  // M_n-1 = 0 drops out of the last row
    rhs[k] = r - factor * rhs[k - 1];
  }
  for (std::size_t k = n - 2; k >= 1; --k)  // back substitution (M_n-1 = 0 already)
    second_derivative_[k] = (rhs[k] - upper[k] * second_derivative_[k + 1]) / diag[k];
}

PathSample SplinePath::at(double t) const {
  PathSample out;
  if (t <= time_s_.front()) {
    out.p_W_m = p_W_m_.front();
    return out;
  }
  if (t >= time_s_.back()) {
    out.p_W_m = p_W_m_.back();
    return out;
  }
  const std::size_t k = static_cast<std::size_t>(std::upper_bound(time_s_.begin(), time_s_.end(), t) -
                                                 time_s_.begin()) - 1;
  // On [t_k, t_k+1] with h = t_k+1 - t_k, A = (t_k+1 - t) / h, B = (t - t_k) / h:
  //   S   = A p_k + B p_k+1 + ((A^3 - A) M_k + (B^3 - B) M_k+1) h^2 / 6
  //   S'  = (p_k+1 - p_k) / h - (3 A^2 - 1) h M_k / 6 + (3 B^2 - 1) h M_k+1 / 6
  //   S'' = A M_k + B M_k+1
  const double h = time_s_[k + 1] - time_s_[k];
  const double A = (time_s_[k + 1] - t) / h, B = (t - time_s_[k]) / h;
  const Eigen::Vector3d& M0 = second_derivative_[k];
  const Eigen::Vector3d& M1 = second_derivative_[k + 1];
  out.p_W_m = A * p_W_m_[k] + B * p_W_m_[k + 1] + ((A * A * A - A) * M0 + (B * B * B - B) * M1) * (h * h / 6.0);
  out.v_W_mps = (p_W_m_[k + 1] - p_W_m_[k]) / h - ((3.0 * A * A - 1.0) * h / 6.0) * M0 +
                ((3.0 * B * B - 1.0) * h / 6.0) * M1;
  out.a_W_mps2 = A * M0 + B * M1;
  return out;
}

PathSample evaluate(const Path& path, double t) {
  return std::visit([t](const auto& p) { return p.at(t); }, path);
}

bool is_flat(const Path& path) {
  return std::holds_alternative<CirclePath>(path) || std::holds_alternative<FigureEightPath>(path);
}

ChannelReference::ChannelReference(std::array<Signal, 4> channels) : channels_(std::move(channels)), flat_(true) {
  for (const Signal& s : channels_) flat_ = flat_ && is_flat(s);
}

ReferenceSample<double> ChannelReference::at(double t) const {
  ReferenceSample<double> r;
  for (int i = 0; i < 4; ++i) {
    const ScalarSample s = evaluate(channels_[static_cast<std::size_t>(i)], t);
    r.value(i) = s.value;
    r.rate(i) = s.rate;
    r.accel(i) = s.accel;
    if (flat_) {
      r.jerk(i) = s.jerk;
      r.snap(i) = s.snap;
    }
  }
  r.flat = flat_;
  return r;
}

ReferenceSample<double> PathReference::at(double t) const {
  const PathSample p = evaluate(path_, t);
  const ScalarSample yaw = evaluate(yaw_, t);
  ReferenceSample<double> r;
  r.value << p.p_W_m, yaw.value;
  r.rate << p.v_W_mps, yaw.rate;
  r.accel << p.a_W_mps2, yaw.accel;
  if (flat_) {
    r.jerk << p.j_W_mps3, yaw.jerk;
    r.snap << p.s_W_mps4, yaw.snap;
  }
  r.flat = flat_;
  return r;
}

}  // namespace quadtune
