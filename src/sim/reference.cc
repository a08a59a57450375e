#include "quadtune/sim/reference.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>

#include <Eigen/Sparse>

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

namespace {

// The index k of the interval [t_k, t_k+1) holding t (the last interval from the last time on).
std::size_t interval_of(const std::vector<double>& times, double t) {
  const auto next = std::upper_bound(times.begin(), times.end(), t);
  const std::size_t k = static_cast<std::size_t>(next - times.begin());
  return std::min(k == 0 ? 0 : k - 1, times.size() - 2);
}

// A spline through timed points rests on its first point up to its first time and on its last
// from its last time on: that sample there, nothing between.
std::optional<PathSample> resting_outside(const std::vector<double>& time_s, const std::vector<Eigen::Vector3d>& p_W_m,
                                          double t) {
  PathSample out;
  if (t <= time_s.front())
    out.p_W_m = p_W_m.front();
  else if (t >= time_s.back())
    out.p_W_m = p_W_m.back();
  else
    return std::nullopt;
  return out;
}

}  // namespace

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
  if (const std::optional<PathSample> rest = resting_outside(time_s_, p_W_m_, t)) return *rest;
  PathSample out;
  const std::size_t k = interval_of(time_s_, t);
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

// ---- Minimum-snap segments (docs/controller.md §7.3) -------------------------------------------

namespace {

// n! / (n - k)!: the factor of tau^(n - k) in d^k/dtau^k tau^n (0 for k > n).
double falling_factorial(int n, int k) {
  if (k > n) return 0.0;
  double f = 1.0;
  for (int i = 0; i < k; ++i) f *= static_cast<double>(n - i);
  return f;
}

void check_times(const std::vector<double>& t, const char* who) {
  if (t.size() < 2) throw std::invalid_argument(std::string(who) + ": needs at least 2 points");
  for (std::size_t k = 1; k < t.size(); ++k)
    if (!(t[k] > t[k - 1])) throw std::invalid_argument(std::string(who) + ": times must increase strictly");
}

}  // namespace

MinimumSnapPath::MinimumSnapPath(std::vector<Waypoint> points) : points_(std::move(points)) {
  for (const Waypoint& w : points_) times_.push_back(w.time_s);
  check_times(times_, "MinimumSnapPath");
  const int N = static_cast<int>(points_.size()) - 1;  // segments
  std::vector<double> T(static_cast<std::size_t>(N));
  double T_ref = 0.0;
  for (int s = 0; s < N; ++s) {
    T[static_cast<std::size_t>(s)] = times_[static_cast<std::size_t>(s) + 1] - times_[static_cast<std::size_t>(s)];
    T_ref += T[static_cast<std::size_t>(s)] / N;
  }

  // Unknowns: c_s,i (segment s, power i of tau) at column 8 s + i. The cost
  //   J = sum_s T_s^-7 c_s' H c_s,  H_ij = i!/(i-4)! j!/(j-4)! / (i + j - 7)  (i, j >= 4)
  // (d^4/dt^4 = T^-4 d^4/dtau^4 and dt = T dtau), here scaled by T_ref^7; the constraints A c = b
  // below, derivative rows in units of T_ref. KKT system: [H A'; A 0] [c; lambda] = [0; b].
  const int n_c = 8 * N;
  std::vector<Eigen::Triplet<double>> kkt;
  for (int s = 0; s < N; ++s) {
    const double w = std::pow(T_ref / T[static_cast<std::size_t>(s)], 7);
    for (int i = 4; i < 8; ++i)
      for (int j = 4; j < 8; ++j)
        kkt.emplace_back(8 * s + i, 8 * s + j,
                         w * falling_factorial(i, 4) * falling_factorial(j, 4) / static_cast<double>(i + j - 7));
  }
  std::vector<Eigen::RowVector3d> b;
  int row = 0;
  // Row r gets sign (T_ref / T_s)^k d^k q_s / dtau^k at tau = 0 or 1 (and its transpose column).
  auto add_derivative = [&](int r, int s, int k, bool at_end, double sign) {
    const double scale = sign * std::pow(T_ref / T[static_cast<std::size_t>(s)], k);
    for (int i = k; i < 8; ++i) {
      if (!at_end && i != k) continue;  // tau^(i-k) = 0 at tau = 0 unless i = k
      const double v = scale * falling_factorial(i, k);
      kkt.emplace_back(n_c + r, 8 * s + i, v);
      kkt.emplace_back(8 * s + i, n_c + r, v);
    }
  };
  for (int s = 0; s < N; ++s) {  // every waypoint hit, at both ends of each segment
    add_derivative(row++, s, 0, false, 1.0);
    b.push_back(points_[static_cast<std::size_t>(s)].p_W_m.transpose());
    add_derivative(row++, s, 0, true, 1.0);
    b.push_back(points_[static_cast<std::size_t>(s) + 1].p_W_m.transpose());
  }
  for (int k = 1; k <= 3; ++k) {  // at rest at both ends
    add_derivative(row++, 0, k, false, 1.0);
    b.push_back(Eigen::RowVector3d::Zero());
    add_derivative(row++, N - 1, k, true, 1.0);
    b.push_back(Eigen::RowVector3d::Zero());
  }
  for (int s = 0; s + 1 < N; ++s)  // velocity .. snap continuous at interior waypoints
    for (int k = 1; k <= 4; ++k) {
      add_derivative(row, s, k, true, 1.0);
      add_derivative(row++, s + 1, k, false, -1.0);
      b.push_back(Eigen::RowVector3d::Zero());
    }
  const int n = n_c + row;
  Eigen::SparseMatrix<double> K(n, n);
  K.setFromTriplets(kkt.begin(), kkt.end());
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(n, 3);
  for (int r = 0; r < row; ++r) rhs.row(n_c + r) = b[static_cast<std::size_t>(r)];
  Eigen::SparseLU<Eigen::SparseMatrix<double>> lu;
  lu.compute(K);
  if (lu.info() != Eigen::Success) throw std::invalid_argument("MinimumSnapPath: singular KKT system");
  Eigen::MatrixXd x = lu.solve(rhs);
  x += lu.solve(rhs - K * x);  // one step of iterative refinement
  coefficients_.resize(static_cast<std::size_t>(N));
  for (int s = 0; s < N; ++s) coefficients_[static_cast<std::size_t>(s)] = x.block<8, 3>(8 * s, 0);
}

Eigen::Vector3d MinimumSnapPath::derivative(double t, int order, bool from_left) const {
  // d^k p / dt^k = T^-k sum_i i!/(i-k)! c_i tau^(i-k), by Horner's rule in tau
  std::size_t s = interval_of(times_, t);
  if (from_left && s > 0 && t == times_[s]) --s;
  const double T = times_[s + 1] - times_[s], tau = (t - times_[s]) / T;
  const Eigen::Matrix<double, 8, 3>& c = coefficients_[s];
  Eigen::RowVector3d sum = Eigen::RowVector3d::Zero();
  for (int i = 7; i >= order; --i) sum = sum * tau + falling_factorial(i, order) * c.row(i);
  return sum.transpose() / std::pow(T, order);
}

PathSample MinimumSnapPath::at(double t) const {
  PathSample out;
  if (t <= times_.front()) {
    out.p_W_m = points_.front().p_W_m;
    return out;
  }
  if (t >= times_.back()) {
    out.p_W_m = points_.back().p_W_m;
    return out;
  }
  out.p_W_m = derivative(t, 0);
  out.v_W_mps = derivative(t, 1);
  out.a_W_mps2 = derivative(t, 2);
  out.j_W_mps3 = derivative(t, 3);
  out.s_W_mps4 = derivative(t, 4);
  return out;
}

double MinimumSnapPath::snap_cost() const {
  double J = 0.0;
  for (std::size_t s = 0; s < coefficients_.size(); ++s) {
    const double T = times_[s + 1] - times_[s];
    for (int i = 4; i < 8; ++i)
      for (int j = 4; j < 8; ++j)
        J += coefficients_[s].row(i).dot(coefficients_[s].row(j)) * falling_factorial(i, 4) *
             falling_factorial(j, 4) / static_cast<double>(i + j - 7) / std::pow(T, 7);
  }
  return J;
}

// ---- Quintic interpolating spline (docs/controller.md §7.3) ------------------------------------

namespace {

// On an interval of length h with y_1 - y_0 = D, the quintic Hermite polynomial in tau = (t - t_0)/h
//   q = y_0 + h v_0 tau + (h^2 a_0 / 2) tau^2 + a3 tau^3 + a4 tau^4 + a5 tau^5
// has (with d_i = h v_i, s_i = h^2 a_i)
//   a3 =  10 D - 6 d_0 - 4 d_1 - 1.5 s_0 + 0.5 s_1
//   a4 = -15 D + 8 d_0 + 7 d_1 + 1.5 s_0 -     s_1
//   a5 =   6 D - 3 d_0 - 3 d_1 - 0.5 s_0 + 0.5 s_1
// HermiteForm is scale (w3 a3 + w4 a4 + w5 a5) as coefficients of v_0, a_0, v_1, a_1 and D.
struct HermiteForm {
  double v0, a0, v1, a1, D;
};

HermiteForm hermite_form(double w3, double w4, double w5, double h, double scale) {
  const double h2 = h * h;
  return {scale * h * (-6.0 * w3 + 8.0 * w4 - 3.0 * w5), scale * h2 * (-1.5 * w3 + 1.5 * w4 - 0.5 * w5),
          scale * h * (-4.0 * w3 + 7.0 * w4 - 3.0 * w5), scale * h2 * (0.5 * w3 - w4 + 0.5 * w5),
          scale * (10.0 * w3 - 15.0 * w4 + 6.0 * w5)};
}

// jerk = q3 / h^3 with q3 = 6 a3 + 24 a4 tau + 60 a5 tau^2, snap = q4 / h^4 with
// q4 = 24 a4 + 120 a5 tau, at tau = 0 (start) or 1 (end), times unit^3 (unit^4), a row scale.
HermiteForm jerk_form(double h, bool at_end, double unit) {
  const double scale = std::pow(unit / h, 3);
  return at_end ? hermite_form(6.0, 24.0, 60.0, h, scale) : hermite_form(6.0, 0.0, 0.0, h, scale);
}
HermiteForm snap_form(double h, bool at_end, double unit) {
  const double scale = std::pow(unit / h, 4);
  return at_end ? hermite_form(0.0, 24.0, 120.0, h, scale) : hermite_form(0.0, 24.0, 0.0, h, scale);
}

}  // namespace

QuinticSplinePath::QuinticSplinePath(std::vector<double> time_s, std::vector<Eigen::Vector3d> p_W_m)
    : time_s_(std::move(time_s)), p_W_m_(std::move(p_W_m)) {
  if (p_W_m_.size() != time_s_.size()) throw std::invalid_argument("QuinticSplinePath: one position per time");
  check_times(time_s_, "QuinticSplinePath");
  const int n = static_cast<int>(time_s_.size());
  // Unknowns v_k at column 2 k, a_k at 2 k + 1. Rows: jerk and snap zero at the first sample; for each
  // interior sample k, jerk and snap of interval k-1 at its end equal those of interval k at its
  // start; jerk and snap zero at the last sample: 2 n rows, each scaled by the local spacing.
  std::vector<Eigen::Triplet<double>> a;
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(2 * n, 3);
  auto h = [&](int interval) {
    return time_s_[static_cast<std::size_t>(interval) + 1] - time_s_[static_cast<std::size_t>(interval)];
  };
  auto add = [&](int r, int interval, const HermiteForm& f, double sign) {
    const int c = 2 * interval;
    a.emplace_back(r, c, sign * f.v0);
    a.emplace_back(r, c + 1, sign * f.a0);
    a.emplace_back(r, c + 2, sign * f.v1);
    a.emplace_back(r, c + 3, sign * f.a1);
    const Eigen::Vector3d D =
        p_W_m_[static_cast<std::size_t>(interval) + 1] - p_W_m_[static_cast<std::size_t>(interval)];
    rhs.row(r) -= sign * f.D * D.transpose();
  };
  add(0, 0, jerk_form(h(0), false, h(0)), 1.0);
  add(1, 0, snap_form(h(0), false, h(0)), 1.0);
  for (int k = 1; k + 1 < n; ++k) {
    const double unit = 0.5 * (h(k - 1) + h(k));
    add(2 * k, k - 1, jerk_form(h(k - 1), true, unit), 1.0);
    add(2 * k, k, jerk_form(h(k), false, unit), -1.0);
    add(2 * k + 1, k - 1, snap_form(h(k - 1), true, unit), 1.0);
    add(2 * k + 1, k, snap_form(h(k), false, unit), -1.0);
  }
  add(2 * n - 2, n - 2, jerk_form(h(n - 2), true, h(n - 2)), 1.0);
  add(2 * n - 1, n - 2, snap_form(h(n - 2), true, h(n - 2)), 1.0);
  Eigen::SparseMatrix<double> A(2 * n, 2 * n);
  A.setFromTriplets(a.begin(), a.end());  // entries at the same place are summed
  Eigen::SparseLU<Eigen::SparseMatrix<double>> lu;
  lu.compute(A);
  if (lu.info() != Eigen::Success) throw std::invalid_argument("QuinticSplinePath: singular spline system");
  Eigen::MatrixXd x = lu.solve(rhs);
  x += lu.solve(rhs - A * x);  // one step of iterative refinement
  rate_.resize(static_cast<std::size_t>(n));
  accel_.resize(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    rate_[static_cast<std::size_t>(k)] = x.row(2 * k).transpose();
    accel_[static_cast<std::size_t>(k)] = x.row(2 * k + 1).transpose();
  }
}

PathSample QuinticSplinePath::at(double t) const {
  if (const std::optional<PathSample> rest = resting_outside(time_s_, p_W_m_, t)) return *rest;
  PathSample out;
  const std::size_t k = interval_of(time_s_, t);
  const double h = time_s_[k + 1] - time_s_[k], tau = (t - time_s_[k]) / h;
  const Eigen::Vector3d D = p_W_m_[k + 1] - p_W_m_[k];
  const Eigen::Vector3d d0 = h * rate_[k], d1 = h * rate_[k + 1];
  const Eigen::Vector3d s0 = h * h * accel_[k], s1 = h * h * accel_[k + 1];
  const Eigen::Vector3d a3 = 10.0 * D - 6.0 * d0 - 4.0 * d1 - 1.5 * s0 + 0.5 * s1;
  const Eigen::Vector3d a4 = -15.0 * D + 8.0 * d0 + 7.0 * d1 + 1.5 * s0 - s1;
  const Eigen::Vector3d a5 = 6.0 * D - 3.0 * d0 - 3.0 * d1 - 0.5 * s0 + 0.5 * s1;
  // q and its tau-derivatives (Horner); d^k/dt^k = h^-k d^k/dtau^k
  out.p_W_m = p_W_m_[k] + tau * (d0 + tau * (0.5 * s0 + tau * (a3 + tau * (a4 + tau * a5))));
  out.v_W_mps = (d0 + tau * (s0 + tau * (3.0 * a3 + tau * (4.0 * a4 + tau * 5.0 * a5)))) / h;
  out.a_W_mps2 = (s0 + tau * (6.0 * a3 + tau * (12.0 * a4 + tau * 20.0 * a5))) / (h * h);
  out.j_W_mps3 = (6.0 * a3 + tau * (24.0 * a4 + tau * 60.0 * a5)) / (h * h * h);
  out.s_W_mps4 = (24.0 * a4 + tau * 120.0 * a5) / (h * h * h * h);
  return out;
}

PathSample evaluate(const Path& path, double t) {
  return std::visit([t](const auto& p) { return p.at(t); }, path);
}

bool is_flat(const Path& path) {
  return !std::holds_alternative<WaypointPath>(path) && !std::holds_alternative<SplinePath>(path);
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
