#include "quadtune/sim/distribution.hpp"

#include <cmath>
#include <stdexcept>

namespace quadtune {

namespace {
constexpr double kTwoPi = 6.283185307179586476925286766559;
constexpr int kMaxRejections = 1000000;
}  // namespace

double standard_normal(ScenarioRng& rng) {
  const double u1 = rng.uniform01();  // [0, 1): 1 - u1 is in (0, 1], so the log is finite
  const double u2 = rng.uniform01();
  return std::sqrt(-2.0 * std::log(1.0 - u1)) * std::cos(kTwoPi * u2);
}

double Distribution::truncation_mass() const {
  const double s = std * std::sqrt(2.0);
  return 0.5 * (std::erf((high - mean) / s) - std::erf((low - mean) / s));
}

double Distribution::sample(ScenarioRng& rng) const {
  switch (kind) {
    case DistributionKind::fixed:
      return value;
    case DistributionKind::uniform:
      return rng.uniform(low, high);
    case DistributionKind::normal:
      return mean + std * standard_normal(rng);
    case DistributionKind::truncated_normal:
      for (int i = 0; i < kMaxRejections; ++i) {
        const double x = mean + std * standard_normal(rng);
        if (x >= low && x <= high) return x;
      }
      throw std::runtime_error("truncated normal: no draw in [low, high] after 1e6 tries");
    case DistributionKind::choice: {
      const auto n = static_cast<double>(choice_count);
      const double i = std::floor(n * rng.uniform01());
      return i < n ? i : n - 1.0;
    }
  }
  return value;
}

}  // namespace quadtune
