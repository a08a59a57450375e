#pragma once
// The cost's sensitivity at the tuned gains (docs/cost.md §7), from the exact residual Jacobian the
// Ceres stage uses: with J = 1/2 ||r||^2 and u_j = ln g_j (each searched gain on a relative scale),
//   gradient  dJ/du = J_u^T r,    Gauss-Newton curvature  H = J_u^T J_u,
// and for +-10 % on gain j (du = ln 1.1 or ln 0.9) the quadratic model
//   dJ ~ g_j du + 1/2 H_jj du^2,
// reported beside the cost of the flights actually flown with that gain moved. The eigenvectors of H
// with the smallest eigenvalues are the combinations of gains the data cannot pin down: along them
// the cost is flat to second order.
#include <string>
#include <vector>

#include "quadtune/tune/tuning_cost.hpp"

namespace quadtune {

struct GainSensitivity {
  std::string label;  // "beta[z]"
  double value = 0.0;
  double gradient = 0.0;   // dJ/d ln g
  double curvature = 0.0;  // H_jj
  // Relative cost change J(g (1 +- 0.1))/J - 1: flown, and by the quadratic model. A move that
  // leaves the gain's range or breaks a rule between gains is not flown (flown_* empty, why_* says).
  double predicted_minus = 0.0, predicted_plus = 0.0;
  bool flown_minus_valid = false, flown_plus_valid = false;
  double flown_minus = 0.0, flown_plus = 0.0;
  std::string why_minus, why_plus;
};

struct WeakDirection {
  double relative_eigenvalue = 0.0;       // lambda / lambda_max
  std::vector<double> combination;         // unit vector over the searched gains, in d ln g
};

struct Sensitivity {
  double cost = 0.0;
  std::vector<GainSensitivity> gains;
  std::vector<double> relative_eigenvalues;  // of H, ascending, over the largest
  std::vector<WeakDirection> weak;           // eigenvalues below kWeak of the largest (at least the smallest)
  static constexpr double kWeak = 1e-6;
};

// At theta (the tuned point). Flies one Jet flight per training scenario and 2 double flights per
// gain; a collective under MPI (every rank must call it).
Sensitivity sensitivity_at(const TuningCost& cost, const GainSet& base, const std::vector<double>& theta);

}  // namespace quadtune
