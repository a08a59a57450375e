// The odd ratios h/n nearest to a tuned exponent (tune/odd_ratios.hpp). Expected values come from
// an exhaustive search over every odd pair written independently (Python, in the commit message);
// the property test checks, in integers, that no admissible ratio lies strictly between the two.
#include <gtest/gtest.h>

#include <numeric>

#include "quadtune/tune/odd_ratios.hpp"

namespace quadtune {
namespace {

void expect_ratios(double a, int n_max, std::vector<std::pair<int, int>> expected) {
  const std::vector<OddRatio> got = nearest_odd_ratios(a, n_max);
  ASSERT_EQ(got.size(), expected.size()) << "a = " << a;
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].h, expected[i].first) << "a = " << a << ", ratio " << i;
    EXPECT_EQ(got[i].n, expected[i].second) << "a = " << a << ", ratio " << i;
  }
}

TEST(OddRatios, BracketTheExponentFromBelowAndAbove) {
  expect_ratios(0.95, 99, {{75, 79}, {77, 81}});
  expect_ratios(0.75, 99, {{71, 95}, {73, 97}});
  expect_ratios(0.8, 15, {{7, 9}, {9, 11}});
}

TEST(OddRatios, AnExactRatioIsReturnedOnceAndEdgesHaveOneSide) {
  expect_ratios(0.6, 99, {{3, 5}});
  expect_ratios(0.55, 9, {{5, 9}});     // 5/9 = 0.556 is the smallest ratio with n <= 9
  expect_ratios(0.9999, 99, {{97, 99}});  // nothing above 97/99 with n <= 99
  EXPECT_TRUE(nearest_odd_ratios(0.7, 1).empty());
}

TEST(OddRatios, NoAdmissibleRatioLiesStrictlyBetweenTheTwo) {
  for (int k = 1; k < 200; ++k) {
    const double a = 0.5 + 0.5 * k / 200.0;
    const int n_max = 15 + (k % 5) * 20;
    const std::vector<OddRatio> r = nearest_odd_ratios(a, n_max);
    ASSERT_FALSE(r.empty());
    for (const OddRatio& x : r) {
      EXPECT_EQ(x.h % 2, 1);
      EXPECT_EQ(x.n % 2, 1);
      EXPECT_EQ(std::gcd(x.h, x.n), 1);
      EXPECT_TRUE(x.h < x.n && x.n < 2 * x.h && x.n <= n_max);
    }
    const OddRatio lo = r.front(), hi = r.back();
    if (r.size() == 2) {
      EXPECT_LE(lo.value(), a);
      EXPECT_GE(hi.value(), a);
    }
    for (int n = 3; n <= n_max; n += 2)
      for (int h = n / 2 + 1; h < n; h += 1) {
        if (h % 2 == 0) continue;
        // strictly between lo and hi: lo < h/n < hi, compared in integers
        const bool above_lo = static_cast<long>(h) * lo.n > static_cast<long>(lo.h) * n;
        const bool below_hi = static_cast<long>(h) * hi.n < static_cast<long>(hi.h) * n;
        if (r.size() == 2) {
          EXPECT_FALSE(above_lo && below_hi) << h << "/" << n << " lies between, a = " << a;
        }
      }
  }
}

}  // namespace
}  // namespace quadtune
