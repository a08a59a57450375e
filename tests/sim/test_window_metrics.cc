// The two readings of quadtune compare (sim/flight_record.hpp): compute_metrics_from over a window
// against compute_metrics of the flight's tail alone, and the effort above the reference's
// feedforward against a record whose inputs are that feedforward exactly.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "quadtune/io/problem_file.hpp"
#include "quadtune/sim/simulation.hpp"
#include "test_support.hpp"

namespace quadtune {
namespace {

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

void expect_same(const FlightMetrics& a, const FlightMetrics& b) {
  ASSERT_EQ(a.channel.size(), b.channel.size());
  for (std::size_t c = 0; c < a.channel.size(); ++c) {
    EXPECT_TRUE(same_bits(a.channel[c].rms_error, b.channel[c].rms_error)) << c;
    EXPECT_TRUE(same_bits(a.channel[c].max_abs_error, b.channel[c].max_abs_error)) << c;
  }
  EXPECT_TRUE(same_bits(a.position_rms_error_m, b.position_rms_error_m));
  for (int c = 0; c < 4; ++c) EXPECT_TRUE(same_bits(a.control_effort_rms(c), b.control_effort_rms(c))) << c;
  EXPECT_TRUE(same_bits(a.chattering_mean_squared_increment, b.chattering_mean_squared_increment));
  EXPECT_TRUE(same_bits(a.saturation_time_s, b.saturation_time_s));
  EXPECT_TRUE(same_bits(a.duration_s, b.duration_s));
}

FlightRecord tail(const FlightRecord& r, std::size_t from) {
  FlightRecord t;
  t.mode = r.mode;
  t.outcome = r.outcome;
  for (std::size_t k = from; k < r.size(); ++k) {
    t.time_s.push_back(r.time_s[k]);
    t.state.push_back(r.state[k]);
    t.reference.push_back(r.reference[k]);
    t.inner_reference.push_back(r.inner_reference[k]);
    t.horizontal_error.push_back(r.horizontal_error[k]);
    t.virtual_input.push_back(r.virtual_input[k]);
    t.rotor_command.push_back(r.rotor_command[k]);
    t.saturated_rotors.push_back(r.saturated_rotors[k]);
    t.tilt_floor_active.push_back(r.tilt_floor_active[k]);
    t.channel.push_back(r.channel[k]);
  }
  return t;
}

TEST(WindowMetrics, AWindowIsTheMetricsOfTheFlightsTail) {
  Problem problem = load_problem(test::source_path("problems/paper.json"));
  problem.timing.duration_s = 2.0;
  const SimulationResult r = simulate_flight(problem, problem.gain_set, Scenario::realise(problem.scenario));
  const double hover = problem.gain_set.nominal.weight_N();
  // Before the first tick: the whole flight, bit for bit.
  expect_same(compute_metrics_from(r.record, hover, -1.0), r.metrics);
  expect_same(compute_metrics_from(r.record, hover, 0.0), r.metrics);
  // From t = 1 s: the metrics of the ticks at t >= 1 alone.
  std::size_t first = 0;
  while (r.record.time_s[first] < 1.0) ++first;
  ASSERT_GT(first, 900u);
  const FlightMetrics window = compute_metrics_from(r.record, hover, 1.0);
  expect_same(window, compute_metrics(tail(r.record, first), hover));
  EXPECT_NEAR(window.duration_s, 1.0, 2e-3);
  EXPECT_NE(window.channel[0].rms_error, r.metrics.channel[0].rms_error);
}

TEST(WindowMetrics, EffortAboveFeedforwardIsZeroForTheFeedforwardItself) {
  // Inputs equal to c_nom (r_ddot - f_nom) of a sine reference: nothing above the feedforward
  // (up to the second difference's O(dt^2) error); 1 N more thrust: 1 N above it in z.
  const Eigen::Vector4d c_nom(1.2, 0.01, 0.02, 0.03);
  const double g = 9.8, dt = 1e-3;
  FlightRecord r;
  for (int k = 0; k <= 3000; ++k) {
    const double t = k * dt;
    const Eigen::Vector4d ref(std::sin(t), 0.5 * std::sin(2 * t), std::cos(t), 0.2 * t * t);
    const Eigen::Vector4d ddr(-std::sin(t), -2.0 * std::sin(2 * t), -std::cos(t), 0.4);
    r.time_s.push_back(t);
    r.inner_reference.push_back(ref);
    r.virtual_input.push_back(c_nom.cwiseProduct(ddr - Eigen::Vector4d(-g, 0, 0, 0)));
  }
  const Eigen::Vector4d none = effort_above_feedforward_rms(r, c_nom, g, -std::numeric_limits<double>::infinity());
  for (int c = 0; c < 4; ++c) EXPECT_LT(none(c), 2e-4 * c_nom(c)) << c;  // the one-sided ends: O(dt) there
  for (auto& u : r.virtual_input) u(0) += 1.0;
  const Eigen::Vector4d one = effort_above_feedforward_rms(r, c_nom, g, 1.0);
  EXPECT_NEAR(one(0), 1.0, 1e-4);
  EXPECT_LT(one(1), 2e-4 * c_nom(1));
}

}  // namespace
}  // namespace quadtune
