#include "quadtune/tune/search_space.hpp"

#include <algorithm>

namespace quadtune {

std::string SearchParameter::label() const {
  std::string s = gain + "[";
  for (std::size_t i = 0; i < channels.size(); ++i) s += (i ? "," : "") + channels[i];
  return s + "]";
}

std::vector<double> SearchSpace::theta_of(const GainSet& set) const {
  std::vector<double> theta;
  for (const SearchParameter& p : parameters) {
    const double v = p.outer_loop ? set.gains.outer(p.gain_index)
                                  : set.gains.channel[static_cast<std::size_t>(p.channel_indices[0])](p.gain_index);
    theta.push_back(std::clamp(p.theta_of(v), 0.0, 1.0));
  }
  return theta;
}

GainSet SearchSpace::apply(const GainSet& base, const std::vector<double>& theta) const {
  GainSet set = base;
  set.gains = gains<double>(base.gains, theta.data());
  return set;
}

}  // namespace quadtune
