#pragma once
// The exponent a = h/n of the NN-TSMC surface (paper eq. 32) asks for positive odd integers
// h < n < 2h, so that sig(x)^a is a real odd power; the tuner searches a as a real number in
// (1/2, 1). `quadtune export` reports, per channel, the nearest such ratios with n up to a bound
// (docs/formats.md §8).
#include <numeric>
#include <vector>

namespace quadtune {

struct OddRatio {
  int h = 1, n = 1;
  double value() const { return static_cast<double>(h) / n; }
};

// The ratios h/n (odd, in lowest terms, h < n < 2h, 3 <= n <= n_max) nearest to a from below and
// from above, in increasing order: one ratio when a is one exactly, none when n_max < 3.
inline std::vector<OddRatio> nearest_odd_ratios(double a, int n_max) {
  bool have_below = false, have_above = false;
  OddRatio below, above;
  for (int n = 3; n <= n_max; n += 2) {
    for (int h = n / 2 + 1; h < n; ++h) {  // n < 2h <=> h > n/2
      if (h % 2 == 0 || std::gcd(h, n) != 1) continue;
      const OddRatio r{h, n};
      // Compared as fractions (h n' vs h' n), not as rounded doubles.
      const auto cmp_a = [&](const OddRatio& x) { return x.value() - a; };
      if (cmp_a(r) <= 0.0 && (!have_below || static_cast<long>(r.h) * below.n > static_cast<long>(below.h) * r.n)) {
        below = r;
        have_below = true;
      }
      if (cmp_a(r) >= 0.0 && (!have_above || static_cast<long>(r.h) * above.n < static_cast<long>(above.h) * r.n)) {
        above = r;
        have_above = true;
      }
    }
  }
  std::vector<OddRatio> out;
  if (have_below) out.push_back(below);
  if (have_above && (!have_below || above.h != below.h || above.n != below.n)) out.push_back(above);
  return out;
}

}  // namespace quadtune
