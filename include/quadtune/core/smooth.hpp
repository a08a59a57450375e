#pragma once
// The non-smooth pieces of sliding mode control in one place, each with its treatment at 0
// (style note 2). All work for double, float and ceres::Jet; the Jet behaviour at 0 is tested.
//
//   sig(x)^p = sign(x) |x|^p           (docs/controller.md notation)
//     exact (smoothing eps = 0): 0 at x = 0 with zero derivative. For p < 1 the true derivative
//     there is infinite; we return 0 rather than inf/NaN (ceres' pow(0, p < 1) gives NaN slots).
//     smoothed (eps > 0): x (x^2 + eps^2)^((p - 1)/2), smooth everywhere, equal to sig(x)^p for |x| >> eps.
//   switching S(k) with boundary layer eps: sign (the paper), sat(k/eps), tanh(k/eps).
#include <cmath>

namespace quadtune {

enum class SwitchingFunction { sign, sat, tanh };

inline const char* to_string(SwitchingFunction s) {
  return s == SwitchingFunction::sign ? "sign" : (s == SwitchingFunction::sat ? "sat" : "tanh");
}

template <typename T>
T sign_of(const T& x) {
  if (x > T(0.0)) return T(1.0);
  if (x < T(0.0)) return T(-1.0);
  return T(0.0);
}

template <typename T>
T abs_value(const T& x) {  // |x| with derivative 0 at exactly 0 (ceres' abs gives +-1 there)
  if (x > T(0.0)) return x;
  if (x < T(0.0)) return -x;
  return T(0.0) * x;
}

template <typename T>
T clamp_value(const T& x, const T& lo, const T& hi) {
  if (x < lo) return lo;
  if (x > hi) return hi;
  return x;
}

// sig(x)^p, exact when smoothing == 0 (see above).
template <typename T>
T signed_power(const T& x, const T& p, double smoothing) {
  using std::exp;
  using std::log;
  if (smoothing > 0.0) {
    const T r2 = x * x + T(smoothing * smoothing);
    return x * exp(T(0.5) * (p - T(1.0)) * log(r2));
  }
  if (x > T(0.0)) return exp(p * log(x));
  if (x < T(0.0)) return -exp(p * log(-x));
  return T(0.0) * x;
}

// |x|^p with |x| floored at `floor` > 0 (the `tsm` surface's singular term |e|^(a-1), docs/controller.md §4, paper eq. 34).
template <typename T>
T floored_power(const T& x, const T& p, const T& floor) {
  using std::exp;
  using std::log;
  T m = abs_value(x);
  if (m < floor) m = floor;
  return exp(p * log(m));
}

template <typename T>
T switching(SwitchingFunction kind, const T& k, const T& boundary_layer) {
  using std::tanh;
  switch (kind) {
    case SwitchingFunction::sign:
      return sign_of(k);
    case SwitchingFunction::sat:
      return clamp_value(k / boundary_layer, T(-1.0), T(1.0));
    case SwitchingFunction::tanh:
      return tanh(k / boundary_layer);
  }
  return T(0.0);
}

// Angle difference wrapped to (-pi, pi]: yaw errors across the +-pi seam.
template <typename T>
T wrap_angle(const T& angle) {
  using std::atan2;
  using std::cos;
  using std::sin;
  return atan2(sin(angle), cos(angle));
}

}  // namespace quadtune
