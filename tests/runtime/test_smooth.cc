// The non-smooth pieces of sliding mode (smooth.hpp): each equals its mathematical definition
// away from 0, and at 0 it has the treatment the header documents, in double and under ceres::Jet
// (where pow(0, p < 1) would give inf or NaN derivative slots).
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "quadtune/core/smooth.hpp"

namespace quadtune {
namespace {

using Jet = ceres::Jet<double, 1>;

Jet variable(double x) { return Jet(x, 0); }  // dx/dx = 1 in slot 0
Jet constant(double x) { return Jet(x); }

// sig(x)^p written out from its definition.
double sig_power(double x, double p) { return (x > 0.0 ? 1.0 : -1.0) * std::pow(std::abs(x), p); }

const std::vector<double> kExponents = {0.3, 5.0 / 7.0, 0.9, 1.0 / 0.9, 1.4, 2.0 - 1.0 / 0.75};

TEST(SignedPower, ExactFormIsSignTimesPowerAwayFromZero) {
  for (double p : kExponents)
    for (double x : {-3.7, -1.0, -0.2, -1e-6, 1e-9, 0.05, 1.0, 2.5, 40.0}) {
      const double expected = sig_power(x, p);
      EXPECT_NEAR(signed_power(x, p, 0.0), expected, 1e-14 * std::abs(expected)) << "x " << x << " p " << p;
    }
}

TEST(SignedPower, ExactFormAwayFromZeroHasTheAnalyticJetDerivative) {
  // d/dx sig(x)^p = p |x|^(p-1) on both sides of 0.
  for (double p : kExponents)
    for (double x : {-2.0, -0.01, 0.3, 5.0}) {
      const Jet y = signed_power(variable(x), constant(p), 0.0);
      EXPECT_NEAR(y.a, sig_power(x, p), 1e-14 * std::abs(y.a));
      const double expected = p * std::pow(std::abs(x), p - 1.0);
      EXPECT_NEAR(y.v[0], expected, 1e-12 * expected) << "x " << x << " p " << p;
    }
}

TEST(SignedPower, ExactFormAtZeroIsZeroWithZeroDerivativeUnderJets) {
  for (double p : kExponents) {
    EXPECT_EQ(signed_power(0.0, p, 0.0), 0.0);
    // x seeded, and the exponent seeded too (the tuner differentiates w.r.t. a).
    const Jet y = signed_power(variable(0.0), constant(p), 0.0);
    EXPECT_EQ(y.a, 0.0) << "p " << p;
    EXPECT_EQ(y.v[0], 0.0) << "p " << p << ": derivative at 0 must be 0, not NaN or inf";
    const Jet yp = signed_power(constant(0.0), variable(p), 0.0);
    EXPECT_EQ(yp.a, 0.0);
    EXPECT_EQ(yp.v[0], 0.0) << "p " << p;
  }
  // What the header guards against: ceres' own pow at 0 has no finite derivative for p < 1.
  const Jet naive = pow(variable(0.0), 0.5);
  EXPECT_FALSE(std::isfinite(naive.v[0]));
}

TEST(SignedPower, SmoothedFormHasAFiniteDerivativeAtZero) {
  // x (x^2 + eps^2)^((p-1)/2) has derivative (eps^2)^((p-1)/2) at x = 0.
  for (double eps : {1e-3, 1e-2, 0.3})
    for (double p : kExponents) {
      const Jet y = signed_power(variable(0.0), constant(p), eps);
      EXPECT_EQ(y.a, 0.0);
      ASSERT_TRUE(std::isfinite(y.v[0])) << "eps " << eps << " p " << p;
      const double expected = std::pow(eps * eps, 0.5 * (p - 1.0));
      EXPECT_NEAR(y.v[0], expected, 1e-12 * expected) << "eps " << eps << " p " << p;
    }
}

TEST(SignedPower, SmoothedFormIsSmoothAcrossZero) {
  // Its derivative is continuous through 0: values just either side of 0 approach the value at 0.
  const double eps = 1e-3;
  for (double p : kExponents) {
    const double d0 = signed_power(variable(0.0), constant(p), eps).v[0];
    for (double x : {-1e-9, 1e-9}) {
      const double d = signed_power(variable(x), constant(p), eps).v[0];
      EXPECT_NEAR(d, d0, 1e-6 * d0) << "p " << p << " x " << x;
    }
    // and it is odd: sig(-x) = -sig(x)
    for (double x : {1e-4, 2e-3, 0.7})
      EXPECT_DOUBLE_EQ(signed_power(-x, p, eps), -signed_power(x, p, eps));
  }
}

TEST(SignedPower, SmoothedFormEqualsExactFormForLargeArguments) {
  const double eps = 1e-3;
  for (double p : kExponents)
    for (double x : {-50.0, -3.0, -1.0, 1.0, 2.0, 10.0, 300.0}) {  // |x| >= 1000 eps
      const double exact = sig_power(x, p);
      EXPECT_NEAR(signed_power(x, p, eps), exact, 1e-6 * std::abs(exact)) << "x " << x << " p " << p;
    }
}

TEST(Switching, SatIsTheClippedBoundaryLayer) {
  const double eps = 0.2;
  EXPECT_DOUBLE_EQ(switching(SwitchingFunction::sat, 0.1, eps), 0.5);
  EXPECT_DOUBLE_EQ(switching(SwitchingFunction::sat, -0.05, eps), -0.25);
  EXPECT_DOUBLE_EQ(switching(SwitchingFunction::sat, 0.0, eps), 0.0);
  EXPECT_DOUBLE_EQ(switching(SwitchingFunction::sat, 0.2, eps), 1.0);
  EXPECT_DOUBLE_EQ(switching(SwitchingFunction::sat, 0.2000001, eps), 1.0);
  EXPECT_DOUBLE_EQ(switching(SwitchingFunction::sat, 7.0, eps), 1.0);
  EXPECT_DOUBLE_EQ(switching(SwitchingFunction::sat, -7.0, eps), -1.0);
  // Jet: slope 1/eps inside the layer, 0 outside.
  EXPECT_DOUBLE_EQ(switching(SwitchingFunction::sat, variable(0.1), constant(eps)).v[0], 1.0 / eps);
  EXPECT_EQ(switching(SwitchingFunction::sat, variable(3.0), constant(eps)).v[0], 0.0);
}

TEST(Switching, TanhIsTanhOfKOverEps) {
  for (double eps : {1e-3, 0.05, 1.0})
    for (double k : {-2.0, -0.03, 0.0, 1e-4, 0.01, 0.5, 9.0}) {
      EXPECT_DOUBLE_EQ(switching(SwitchingFunction::tanh, k, eps), std::tanh(k / eps)) << k << " " << eps;
      const Jet s = switching(SwitchingFunction::tanh, variable(k), constant(eps));
      const double th = std::tanh(k / eps);
      EXPECT_NEAR(s.v[0], (1.0 - th * th) / eps, 1e-12 / eps);
    }
}

TEST(Switching, SignIsTheSignum) {
  for (double eps : {1e-3, 1.0}) {
    EXPECT_EQ(switching(SwitchingFunction::sign, 1e-12, eps), 1.0);
    EXPECT_EQ(switching(SwitchingFunction::sign, 4.0, eps), 1.0);
    EXPECT_EQ(switching(SwitchingFunction::sign, -1e-12, eps), -1.0);
    EXPECT_EQ(switching(SwitchingFunction::sign, -4.0, eps), -1.0);
    EXPECT_EQ(switching(SwitchingFunction::sign, 0.0, eps), 0.0);
  }
  const Jet s = switching(SwitchingFunction::sign, variable(0.0), constant(0.1));
  EXPECT_EQ(s.a, 0.0);
  EXPECT_EQ(s.v[0], 0.0);
}

TEST(AbsValue, IsAbsWithZeroDerivativeAtZero) {
  EXPECT_EQ(abs_value(-2.5), 2.5);
  EXPECT_EQ(abs_value(2.5), 2.5);
  EXPECT_EQ(abs_value(0.0), 0.0);
  EXPECT_EQ(abs_value(variable(-2.0)).v[0], -1.0);
  EXPECT_EQ(abs_value(variable(2.0)).v[0], 1.0);
  const Jet z = abs_value(variable(0.0));
  EXPECT_EQ(z.a, 0.0);
  EXPECT_EQ(z.v[0], 0.0);
}

TEST(WrapAngle, MapsIntoMinusPiPi) {
  constexpr double pi = std::numbers::pi;
  EXPECT_NEAR(wrap_angle(3.5), 3.5 - 2.0 * pi, 1e-15);
  EXPECT_NEAR(wrap_angle(-3.5), 2.0 * pi - 3.5, 1e-15);
  EXPECT_NEAR(wrap_angle(0.3), 0.3, 1e-16);
  EXPECT_NEAR(wrap_angle(0.3 + 6.0 * pi), 0.3, 1e-14);
  EXPECT_NEAR(wrap_angle(pi), pi, 1e-15);  // the upper end is included
  // Derivative 1 everywhere (the wrap is a shift).
  EXPECT_NEAR(wrap_angle(variable(3.5)).v[0], 1.0, 1e-15);
}

TEST(Clamp, ClipsToTheInterval) {
  EXPECT_EQ(clamp_value(5.0, -1.0, 2.0), 2.0);
  EXPECT_EQ(clamp_value(-5.0, -1.0, 2.0), -1.0);
  EXPECT_EQ(clamp_value(0.5, -1.0, 2.0), 0.5);
}

// ---- the two equivalent-control terms of docs/controller.md §4 near the origin --------------------------

std::vector<double> tiny_values() {
  std::vector<double> v;
  for (double x = 1e-1; x >= 1e-300; x *= 1e-3) v.push_back(x);
  v.push_back(std::numeric_limits<double>::denorm_min());
  return v;
}

TEST(EquivalentControl, NtsmTermGoesToZeroWithTheErrorRate) {
  // ntsm: beta a sig(e_dot)^(2 - 1/a), 2 - 1/a in (0, 1) for a in (1/2, 1): bounded, and -> 0.
  const double beta = 8.0;
  for (double a : {0.51, 0.6, 5.0 / 7.0, 0.8, 0.99}) {
    const double q = 2.0 - 1.0 / a;
    ASSERT_GT(q, 0.0);
    ASSERT_LT(q, 1.0);
    double previous = std::numeric_limits<double>::infinity();
    for (double e_dot : tiny_values()) {
      for (double sign : {1.0, -1.0}) {
        const double term = beta * a * signed_power(sign * e_dot, q, 0.0);
        ASSERT_TRUE(std::isfinite(term));
        EXPECT_NEAR(term, sign * beta * a * std::pow(e_dot, q), 1e-13 * beta * a * std::pow(e_dot, q) + 1e-300);
        EXPECT_LE(std::abs(term), beta * a * std::pow(0.1, q) * (1.0 + 1e-12));  // bounded by its value at the sweep's start
      }
      const double magnitude = beta * a * signed_power(e_dot, q, 0.0);
      EXPECT_LT(magnitude, previous) << "a " << a << " e_dot " << e_dot;  // decreasing towards 0
      previous = magnitude;
    }
    EXPECT_LT(previous, 1e-3 * beta * a * std::pow(0.1, q)) << "a " << a;  // -> 0 (slowly as a -> 1/2)
    EXPECT_EQ(beta * a * signed_power(0.0, q, 0.0), 0.0);
    // The Jet derivative of the term stays finite at and near 0, too.
    for (double e_dot : {0.0, 1e-12, -1e-12})
      EXPECT_TRUE(std::isfinite(signed_power(variable(e_dot), constant(q), 0.0).v[0]));
  }
}

TEST(EquivalentControl, FlooredTsmTermIsBoundedAsTheErrorGoesToZero) {
  // tsm: beta a |e|^(a-1) e_dot with |e| floored: |term| <= beta a floor^(a-1) |e_dot| for every e.
  const double beta = 8.0;
  for (double floor : {1e-3, 1e-6})
    for (double a : {0.51, 5.0 / 7.0, 0.99}) {
      const double bound_per_rate = beta * a * std::pow(floor, a - 1.0);
      for (double e : tiny_values()) {
        for (double e_dot : {1e-12, 1e-6, 0.3, -2.0}) {
          for (double sign : {1.0, -1.0}) {
            const double term = beta * a * floored_power(sign * e, a - 1.0, floor) * e_dot;
            ASSERT_TRUE(std::isfinite(term));
            EXPECT_LE(std::abs(term), bound_per_rate * std::abs(e_dot) * (1.0 + 1e-12))
                << "e " << sign * e << " e_dot " << e_dot << " a " << a;
          }
        }
        // Above the floor it is the exact |e|^(a-1); below it, the floor's value.
        const double expected = e >= floor ? std::pow(e, a - 1.0) : std::pow(floor, a - 1.0);
        EXPECT_NEAR(floored_power(e, a - 1.0, floor), expected, 1e-12 * expected) << "e " << e;
      }
      // At e = 0 exactly, under Jets: value at the floor, no derivative w.r.t. e.
      const Jet at_zero = floored_power(variable(0.0), constant(a - 1.0), constant(floor));
      EXPECT_NEAR(at_zero.a, std::pow(floor, a - 1.0), 1e-12 * at_zero.a);
      EXPECT_EQ(at_zero.v[0], 0.0);
      // Without the floor the term is unbounded: the singularity the floor removes.
      EXPECT_GT(std::pow(1e-300, a - 1.0), 10.0 * std::pow(floor, a - 1.0));
    }
}

}  // namespace
}  // namespace quadtune
