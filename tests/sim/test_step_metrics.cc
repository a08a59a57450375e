// A step's overshoot and settling time (sim/flight_record.hpp compute_metrics): against their
// definitions on a second-order response whose peak is known in closed form, and the window of
// ticks over which the reference must rest, to the tick.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "quadtune/sim/flight_record.hpp"

namespace quadtune {
namespace {

constexpr double kDt = 1e-3;

// An attitude-mode series of n ticks: the z channel's reference and value as given, the other
// channels at rest at zero.
FlightMetrics metrics_of(const std::vector<double>& reference, const std::vector<double>& value) {
  MetricSeries series(FlightMode::attitude, static_cast<long>(reference.size()) - 1, 9.81);
  for (std::size_t k = 0; k < reference.size(); ++k) {
    const double r[4] = {reference[k], 0.0, 0.0, 0.0};
    const double v[4] = {value[k], 0.0, 0.0, 0.0};
    const double e[4] = {value[k] - reference[k], 0.0, 0.0, 0.0};
    series.add(static_cast<double>(k) * kDt, e, v, r, e[0] * e[0], Eigen::Vector4d(9.81, 0.0, 0.0, 0.0),
               Eigen::Vector4d::Constant(100.0), false, false);
  }
  return compute_metrics(series);
}

// A unit step at 0.5 s answered by an underdamped second-order system, zeta = 0.3, whose first
// peak falls on a tick (omega_d = pi rad/s: 1 s after the step): the overshoot is
// exp(-zeta pi / sqrt(1 - zeta^2)) there, and the settling time the tick after the last one
// outside 1 +- 0.02.
TEST(StepMetrics, OvershootAndSettlingTimeOfASecondOrderStep) {
  const double zeta = 0.3, omega_d = std::numbers::pi, sigma = zeta * omega_d / std::sqrt(1.0 - zeta * zeta);
  const std::size_t n = 10001;
  std::vector<double> reference(n), value(n);
  double last_outside = -1.0;
  for (std::size_t k = 0; k < n; ++k) {
    const double tau = static_cast<double>(k) * kDt - 0.5;
    reference[k] = tau >= 0.0 ? 1.0 : 0.0;
    value[k] = tau >= 0.0 ? 1.0 - std::exp(-sigma * tau) * (std::cos(omega_d * tau) + sigma / omega_d * std::sin(omega_d * tau))
                          : 0.0;
    if (std::abs(value[k] - 1.0) > 0.02) last_outside = static_cast<double>(k + 1) * kDt;
  }
  const FlightMetrics m = metrics_of(reference, value);
  ASSERT_TRUE(m.channel[0].overshoot_percent.has_value());
  ASSERT_TRUE(m.channel[0].settling_time_s.has_value());
  const double peak = 100.0 * std::exp(-zeta * std::numbers::pi / std::sqrt(1.0 - zeta * zeta));
  std::printf("overshoot %.12f %% (closed form %.12f %%), settled at %.3f s\n", *m.channel[0].overshoot_percent, peak,
              *m.channel[0].settling_time_s);
  EXPECT_NEAR(*m.channel[0].overshoot_percent, peak, 1e-10);
  EXPECT_DOUBLE_EQ(*m.channel[0].settling_time_s, last_outside);
  // The envelope exp(-sigma tau) / sqrt(1 - zeta^2) is inside the band from here on:
  EXPECT_LT(*m.channel[0].settling_time_s, 0.5 + std::log(0.02 * std::sqrt(1.0 - zeta * zeta)) / -sigma);
  // The channels at rest have no step.
  EXPECT_FALSE(m.channel[1].overshoot_percent.has_value());
  EXPECT_FALSE(m.channel[1].settling_time_s.has_value());
}

// The reference must rest over the last n / 10 + 1 of a flight's n ticks (a crashed flight's n
// too): a blip at the first of those ticks takes the step metrics away, one at the tick before
// does not.
TEST(StepMetrics, TheReferenceRestsOverTheLastTenthToTheTick) {
  for (const std::size_t n : {25u, 99u, 100u, 101u, 1234u, 10001u}) {
    const std::size_t first_of_tail = n - n / 10 - 1;
    for (const std::size_t blip : {first_of_tail - 1, first_of_tail, n - 2}) {
      std::vector<double> reference(n, 1.0), value(n, 1.0);
      reference[0] = 0.0;
      value[0] = 0.0;
      reference[blip] = 1.0 + 1e-6;  // beyond the tolerance, 1e-9 of the step
      const FlightMetrics m = metrics_of(reference, value);
      EXPECT_EQ(m.channel[0].overshoot_percent.has_value(), blip == first_of_tail - 1) << "n " << n << " blip " << blip;
    }
  }
}

}  // namespace
}  // namespace quadtune
