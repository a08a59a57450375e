#pragma once
// The tuner's variables. Each parameter is one optimizer coordinate theta_j in [0, 1] that sets
// one gain in one or more channels (tying, e.g. roll = pitch), or an outer-loop gain:
//   log scale:    gain = lo (hi / lo)^theta    (positive gains that span decades)
//   linear scale: gain = lo + (hi - lo) theta
// Working in [0, 1] gives every optimizer a well-scaled box. The map is written for any scalar,
// so Jet derivatives flow from theta through the gains into the flight.
#include <cmath>
#include <string>
#include <vector>

#include "quadtune/runtime/gains.hpp"

namespace quadtune {

struct SearchParameter {
  std::string gain;                 // name in the controller's gain table (or the outer loop's)
  std::vector<std::string> channels;  // z, roll, pitch, yaw, or outer_loop
  int gain_index = 0;
  std::vector<int> channel_indices;   // 0..3; empty for the outer loop
  bool outer_loop = false;
  double lo = 0.0, hi = 1.0;
  bool log_scale = false;

  std::string label() const;  // "beta[roll,pitch]"

  template <typename T>
  T gain_value(const T& theta) const {
    using std::exp;
    const T value = log_scale ? T(lo) * exp(theta * T(std::log(hi / lo))) : T(lo) + T(hi - lo) * theta;
    // Rounding may step a hair past a bound at theta = 0 or 1; the gain itself stays inside.
    if (value > T(hi)) return T(hi);
    if (value < T(lo)) return T(lo);
    return value;
  }
  double theta_of(double gain_value) const {
    return log_scale ? std::log(gain_value / lo) / std::log(hi / lo) : (gain_value - lo) / (hi - lo);
  }
};

struct SearchSpace {
  std::vector<SearchParameter> parameters;
  int size() const { return static_cast<int>(parameters.size()); }

  // The gains of `base` with the searched ones replaced by theta's values.
  template <typename T>
  ControllerGains<T> gains(const ControllerGains<double>& base, const T* theta) const {
    ControllerGains<T> g = base.template cast<T>();
    for (std::size_t j = 0; j < parameters.size(); ++j) {
      const SearchParameter& p = parameters[j];
      const T value = p.gain_value(theta[j]);
      if (p.outer_loop) g.outer(p.gain_index) = value;
      for (int c : p.channel_indices) g.channel[static_cast<std::size_t>(c)](p.gain_index) = value;
    }
    return g;
  }

  // theta of a gain set (its values must lie within the bounds; tied channels must agree).
  std::vector<double> theta_of(const GainSet& set) const;
  // The gain set with theta's values, in double.
  GainSet apply(const GainSet& base, const std::vector<double>& theta) const;
};

}  // namespace quadtune
