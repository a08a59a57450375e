#pragma once
// Distributions of a Monte Carlo generator's parameters (docs/formats.md §4): each draw uses only
// ScenarioRng::uniform01() (platform-independent bits, sim/scenario.hpp), never <random>'s
// distributions, whose algorithms differ between standard libraries.
//   fixed             value
//   uniform           low + (high - low) u
//   normal            mean + std z, z = sqrt(-2 ln(1 - u1)) cos(2 pi u2)   (Box-Muller, two draws)
//   truncated_normal  normal draws, rejected until in [low, high] (the loader requires the interval
//                     to hold at least 1e-3 of the probability, so a draw takes < 1000 tries on average)
//   choice            index floor(n u) of n equally likely values (one draw)
#include <cstddef>

#include "quadtune/sim/scenario.hpp"

namespace quadtune {

enum class DistributionKind { fixed, uniform, normal, truncated_normal, choice };

struct Distribution {
  DistributionKind kind = DistributionKind::fixed;
  double value = 0.0;              // fixed
  double low = 0.0, high = 0.0;    // uniform, truncated_normal
  double mean = 0.0, std = 0.0;    // normal, truncated_normal (std > 0)
  std::size_t choice_count = 0;    // choice (>= 1)

  // A real value (fixed, uniform, normal, truncated_normal), or for choice the index as a double.
  double sample(ScenarioRng& rng) const;
  // Probability of [low, high] under N(mean, std^2) (truncated_normal's acceptance rate).
  double truncation_mass() const;
};

// One standard normal draw from two uniforms (Box-Muller, cosine branch).
double standard_normal(ScenarioRng& rng);

}  // namespace quadtune
