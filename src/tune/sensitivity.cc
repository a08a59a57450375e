#include "quadtune/tune/sensitivity.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>

#include "quadtune/runtime/gain_set_file.hpp"

namespace quadtune {
namespace {

// Why the gain set with parameter p moved to `value` cannot be flown, or empty.
std::string why_not_flown(const GainSet& base, const SearchParameter& p, double value) {
  GainSet moved = base;
  const char* kChannels[4] = {"z", "roll", "pitch", "yaw"};
  if (p.outer_loop) {
    const GainInfo& info = outer_loop_gain_table(base.type)[static_cast<std::size_t>(p.gain_index)];
    if (!Range{info.min, info.max, info.min_inclusive, info.max_inclusive}.contains(value))
      return "outside the gain's range";
    moved.gains.outer(p.gain_index) = value;
  }
  for (int c : p.channel_indices) {
    const GainInfo& info = channel_gain_table(base.type, static_cast<std::size_t>(c))[static_cast<std::size_t>(p.gain_index)];
    if (!Range{info.min, info.max, info.min_inclusive, info.max_inclusive}.contains(value))
      return std::string("outside the gain's range in ") + kChannels[c];
    moved.gains.channel[static_cast<std::size_t>(c)](p.gain_index) = value;
  }
  return gain_rule_violation(moved);
}

}  // namespace

Sensitivity sensitivity_at(const TuningCost& cost, const GainSet& base, const std::vector<double>& theta_in) {
  const SearchSpace& space = cost.space();
  const int n = space.size();
  // A hair inside the box: at theta = 0 or 1 the map's clamp (search_space.hpp) would zero the
  // derivative of a gain sitting on its bound. The gains move by about 1e-9 relative.
  std::vector<double> theta = theta_in;
  for (double& t : theta) t = std::min(1.0 - 1e-9, std::max(1e-9, t));

  std::vector<std::vector<double>> jacobians;
  const std::vector<FlightCost<double>> flights = cost.all_residuals(theta.data(), &jacobians);

  // d theta / d ln g per parameter: log scale 1/ln(hi/lo); linear g/(hi - lo).
  Eigen::VectorXd dtheta_du(n);
  std::vector<double> value(static_cast<std::size_t>(n));
  for (int j = 0; j < n; ++j) {
    const SearchParameter& p = space.parameters[static_cast<std::size_t>(j)];
    value[static_cast<std::size_t>(j)] = p.gain_value(theta_in[static_cast<std::size_t>(j)]);
    dtheta_du(j) = p.log_scale ? 1.0 / std::log(p.hi / p.lo) : value[static_cast<std::size_t>(j)] / (p.hi - p.lo);
  }
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(n);
  for (std::size_t s = 0; s < flights.size(); ++s) {
    const auto m = static_cast<Eigen::Index>(flights[s].residuals.size());
    const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> J(jacobians[s].data(), m, n);
    const Eigen::Map<const Eigen::VectorXd> r(flights[s].residuals.data(), m);
    const Eigen::MatrixXd Ju = J * dtheta_du.asDiagonal();
    H += Ju.transpose() * Ju;
    g += Ju.transpose() * r;
  }

  Sensitivity out;
  const GainSet tuned = space.apply(base, theta_in);
  out.cost = cost.evaluate_gains(tuned.gains).cost;
  for (int j = 0; j < n; ++j) {
    const SearchParameter& p = space.parameters[static_cast<std::size_t>(j)];
    GainSensitivity gs;
    gs.label = p.label();
    gs.value = value[static_cast<std::size_t>(j)];
    gs.gradient = g(j);
    gs.curvature = H(j, j);
    for (const double factor : {0.9, 1.1}) {
      const double du = std::log(factor);
      const double predicted = (g(j) * du + 0.5 * H(j, j) * du * du) / out.cost;
      const std::string why = why_not_flown(tuned, p, gs.value * factor);
      double flown = 0.0;
      if (why.empty()) {
        GainSet moved = tuned;
        if (p.outer_loop) moved.gains.outer(p.gain_index) = gs.value * factor;
        for (int c : p.channel_indices) moved.gains.channel[static_cast<std::size_t>(c)](p.gain_index) = gs.value * factor;
        flown = cost.evaluate_gains(moved.gains).cost / out.cost - 1.0;
      }
      if (factor < 1.0) {
        gs.predicted_minus = predicted, gs.flown_minus = flown, gs.flown_minus_valid = why.empty(), gs.why_minus = why;
      } else {
        gs.predicted_plus = predicted, gs.flown_plus = flown, gs.flown_plus_valid = why.empty(), gs.why_plus = why;
      }
    }
    out.gains.push_back(gs);
  }

  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(H);
  const double largest = eigen.eigenvalues().maxCoeff();
  for (int k = 0; k < n; ++k) {
    const double relative = largest > 0.0 ? eigen.eigenvalues()(k) / largest : 0.0;
    out.relative_eigenvalues.push_back(relative);
    if (k == 0 || relative < Sensitivity::kWeak) {
      WeakDirection w;
      w.relative_eigenvalue = relative;
      Eigen::VectorXd v = eigen.eigenvectors().col(k);
      Eigen::Index big = 0;
      v.cwiseAbs().maxCoeff(&big);
      if (v(big) < 0.0) v = -v;  // a fixed sign: the largest component positive
      w.combination.assign(v.data(), v.data() + n);
      out.weak.push_back(w);
    }
  }
  return out;
}

}  // namespace quadtune
