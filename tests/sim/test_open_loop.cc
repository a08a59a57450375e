// Open-loop replay semantics (docs/formats.md §10.2): each row takes effect at its control tick
// (the nearest one when logged a little early or late), is held until the next row's tick, and the
// last sample's command is recorded but not flown. The streamed samples are those kept in a trace.
#include <gtest/gtest.h>

#include "quadtune/io/csv.hpp"
#include "quadtune/sim/open_loop.hpp"
#include "test_support.hpp"

namespace quadtune {
namespace {

RotorCommandSchedule two_rows(double second_row_s, double hover, double step) {
  RotorCommandSchedule s;
  s.time_s = {0.0, second_row_s};
  s.speed_radps = {Eigen::Vector4d::Constant(hover), Eigen::Vector4d::Constant(hover + step)};
  return s;
}

TEST(OpenLoopTicks, NearestTickWithinTheToleranceElseTheNextTick) {
  EXPECT_TRUE(on_control_grid(1.1, 1000.0));          // 1100.0000000000002 periods
  EXPECT_TRUE(on_control_grid(0.0010004, 1000.0));    // 0.4 us late at 1 kHz
  EXPECT_TRUE(on_control_grid(0.0009996, 1000.0));    // 0.4 us early
  EXPECT_FALSE(on_control_grid(0.0010011, 1000.0));   // 1.1e-3 of a period late
  EXPECT_FALSE(on_control_grid(0.0015, 1000.0));
  EXPECT_EQ(first_tick(1.1, 1000.0), 1100);
  EXPECT_EQ(first_tick(0.0010004, 1000.0), 1);
  EXPECT_EQ(first_tick(0.0009996, 1000.0), 1);
  EXPECT_EQ(first_tick(0.0015, 1000.0), 2);  // off the grid (the loader refuses it): the next tick
  EXPECT_EQ(first_tick(0.0, 1000.0), 0);
}

TEST(OpenLoop, ARowLoggedLateTakesEffectAtItsNearestTick) {
  const PlantModel model = PlantModel::from_airframe(test::synthetic_airframe(RotorLayout::x, 0.0));
  const double hover = 500.0;
  const FlightTiming timing{1000.0, 0.005};
  for (const double t_row : {0.002, 0.0020004, 0.0019996}) {
    Rk4Integrator rk4(model, 1);
    const OpenLoopTrace trace = fly_open_loop(state_at_rest<double>(Eigen::Vector3d::Zero(), Eigen::Vector4d::Constant(hover)),
                                              two_rows(t_row, hover, 10.0), timing, rk4);
    ASSERT_EQ(trace.time_s.size(), 6u);
    EXPECT_EQ(trace.command_radps[1](0), hover) << t_row;
    EXPECT_EQ(trace.command_radps[2](0), hover + 10.0) << t_row;  // tick 2, not tick 3
    // Ideal motors: the rotor speed follows the command flown over the previous period.
    EXPECT_EQ(rotor_speeds(trace.state[2])(0), hover) << t_row;
    EXPECT_EQ(rotor_speeds(trace.state[3])(0), hover + 10.0) << t_row;
  }
}

// Duration = the last row's time: that row's command is the last sample's, and never flown.
TEST(OpenLoop, TheLastRowEndsTheFlight) {
  const PlantModel model = PlantModel::from_airframe(test::synthetic_airframe(RotorLayout::x, 0.02));
  const double hover = 500.0;
  const PlantState<double> x0 = state_at_rest<double>(Eigen::Vector3d(0, 0, 1), Eigen::Vector4d::Constant(hover));
  RotorCommandSchedule constant;
  constant.time_s = {0.0};
  constant.speed_radps = {Eigen::Vector4d::Constant(hover)};
  Rk4Integrator a(model, 2), b(model, 2);
  const FlightTiming timing{1000.0, 0.01};
  const OpenLoopTrace with_step = fly_open_loop(x0, two_rows(0.01, hover, 50.0), timing, a);
  const OpenLoopTrace without = fly_open_loop(x0, constant, timing, b);
  ASSERT_EQ(with_step.time_s.size(), 11u);
  EXPECT_DOUBLE_EQ(with_step.time_s.back(), 0.01);
  EXPECT_EQ(with_step.command_radps.back()(0), hover + 50.0);  // recorded at the end
  EXPECT_EQ(with_step.state.back(), without.state.back());     // not flown
  // One period more flies it for that period.
  Rk4Integrator c(model, 2);
  const OpenLoopTrace longer = fly_open_loop(x0, two_rows(0.01, hover, 50.0), FlightTiming{1000.0, 0.011}, c);
  EXPECT_GT(rotor_speeds(longer.state.back())(0), hover + 1.0);
}

TEST(OpenLoop, StreamedSamplesAreTheTracesAndWriteItsBytes) {
  const PlantModel model = PlantModel::from_airframe(test::synthetic_airframe(RotorLayout::x, 0.02));
  const PlantState<double> x0 = state_at_rest<double>(Eigen::Vector3d(0, 0, 1), Eigen::Vector4d::Constant(480.0));
  const RotorCommandSchedule s = two_rows(0.05, 480.0, 30.0);
  const FlightTiming timing{1000.0, 0.2};
  Rk4Integrator a(model, 1), b(model, 1);
  const OpenLoopTrace kept = fly_open_loop(x0, s, timing, a);
  CsvWriter streamed;
  streamed.header(open_loop_trace_columns());
  std::vector<double> row;
  long samples = 0;
  const PlantState<double> end = fly_open_loop(x0, s, timing, b, [&](double t, const PlantState<double>& x, const Eigen::Vector4d& cmd) {
    open_loop_trace_row(t, x, cmd, row);
    streamed.row(row);
    ++samples;
  });
  EXPECT_EQ(samples, 201);
  EXPECT_EQ(end, kept.state.back());
  EXPECT_EQ(streamed.text(), open_loop_trace_csv(kept));
  EXPECT_EQ(streamed.text().substr(0, 30), "time_s,x_m,y_m,z_m,vx_mps,vy_m");
}

}  // namespace
}  // namespace quadtune
