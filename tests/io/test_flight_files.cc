// The closed-loop trace written while the flight goes on (FlightTraceStream, quadtune simulate) is
// the trace of the recorded flight byte for byte, in both number formats and both flight modes, with
// the same metrics and integrator statistics; an uncommitted stream leaves no file behind.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "quadtune/io/flight_files.hpp"
#include "quadtune/io/problem_file.hpp"
#include "quadtune/sim/simulation.hpp"
#include "test_support.hpp"

namespace quadtune {
namespace {

namespace fs = std::filesystem;

class FlightTraceFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("quadtune_flight_files_" + std::to_string(::getpid()) + "_" +
                                         ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  void TearDown() override { fs::remove_all(root_); }
  std::string at(const std::string& name) const { return (root_ / name).string(); }
  fs::path root_;
};

void expect_streamed_equals_recorded(const std::string& problem_file, double duration_s, NumberFormat format,
                                     const std::string& dir) {
  Problem problem = load_problem(test::source_path("problems/" + problem_file));
  problem.timing.duration_s = duration_s;
  const Scenario scenario = Scenario::realise(problem.scenario);
  const GainSet& gains = problem.gain_set;

  const SimulationResult recorded = simulate_flight(problem, gains, scenario);
  write_flight_trace_csv(dir + "/recorded.csv", recorded.record, gains.type, format);

  FlightTraceStream stream(dir + "/streamed.csv", gains.mode, gains.type, format);
  long ticks = 0;
  const StreamedFlight streamed = simulate_flight_streamed(problem, gains, scenario, [&](const Tick<double>& tick) {
    stream.write(tick);
    ++ticks;
  });
  stream.commit();

  EXPECT_EQ(ticks, static_cast<long>(recorded.record.size()));
  std::ifstream a(dir + "/recorded.csv", std::ios::binary), b(dir + "/streamed.csv", std::ios::binary);
  std::ostringstream sa, sb;
  sa << a.rdbuf();
  sb << b.rdbuf();
  ASSERT_GT(sa.str().size(), 1000u);
  EXPECT_TRUE(sa.str() == sb.str()) << problem_file << ": the streamed trace differs from the recorded one";
  EXPECT_EQ(metrics_to_json(streamed.metrics).dump(), metrics_to_json(recorded.metrics).dump());
  EXPECT_EQ(streamed.integrator.rhs_evaluations, recorded.integrator.rhs_evaluations);
  EXPECT_EQ(streamed.integrator.steps, recorded.integrator.steps);
}

TEST_F(FlightTraceFiles, TheStreamedTraceIsTheRecordedOneInAttitudeMode) {
  expect_streamed_equals_recorded("paper.json", 2.0, NumberFormat::ten_digits, root_.string());
}

TEST_F(FlightTraceFiles, TheStreamedTraceIsTheRecordedOneInPositionModeAtFullPrecision) {
  expect_streamed_equals_recorded("crazyflie2_circle.json", 2.0, NumberFormat::full, root_.string());
}

TEST_F(FlightTraceFiles, TheStreamedTraceIsTheRecordedOneForTheSe3Baseline) {
  expect_streamed_equals_recorded("crazyflie2_circle_se3.json", 1.0, NumberFormat::ten_digits, root_.string());
}

TEST_F(FlightTraceFiles, AStreamNeverCommittedLeavesNoFile) {
  {
    FlightTraceStream stream(at("trace.csv"), FlightMode::attitude, ControllerType::nntsmc);
  }
  EXPECT_TRUE(fs::is_empty(root_)) << "an uncommitted trace left a file in " << root_;
}

TEST_F(FlightTraceFiles, AStreamDestroyedMidFlightLeavesNoFile) {
  Problem problem = load_problem(test::source_path("problems/paper.json"));
  problem.timing.duration_s = 3.0;  // 2.1 MB of trace: many flushes of the 64 KiB buffer before the throw
  const Scenario scenario = Scenario::realise(problem.scenario);
  {
    FlightTraceStream stream(at("trace.csv"), problem.gain_set.mode, problem.gain_set.type);
    long ticks = 0;
    EXPECT_THROW(simulate_flight_streamed(problem, problem.gain_set, scenario,
                                          [&](const Tick<double>& tick) {
                                            stream.write(tick);
                                            if (++ticks == 2500) throw std::runtime_error("stop");
                                          }),
                 std::runtime_error);
  }
  EXPECT_TRUE(fs::is_empty(root_)) << "an abandoned trace left a file in " << root_;
}

// A full disk, as the file-size limit (RLIMIT_FSIZE) makes one, in a child process: the error
// reaches the flight as "cannot write" from write(), at the first flush beyond the limit and long
// before the flight's 10 001st tick (not only from commit() at the end), and nothing is left behind.
TEST_F(FlightTraceFiles, AWriteErrorStopsTheFlightAtOnce) {
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    std::signal(SIGXFSZ, SIG_IGN);
    const rlimit limit{2u << 20, 2u << 20};  // 2 MiB of the 7 MB trace
    if (setrlimit(RLIMIT_FSIZE, &limit) != 0) _exit(10);
    long ticks = 0;
    try {
      Problem problem = load_problem(test::source_path("problems/paper.json"));
      const Scenario scenario = Scenario::realise(problem.scenario);
      FlightTraceStream stream(at("trace.csv"), problem.gain_set.mode, problem.gain_set.type);
      simulate_flight_streamed(problem, problem.gain_set, scenario, [&](const Tick<double>& tick) {
        stream.write(tick);
        ++ticks;
      });
      stream.commit();
    } catch (const std::runtime_error& e) {
      if (std::string(e.what()).find("cannot write") == std::string::npos || !fs::is_empty(root_)) _exit(11);
      _exit(ticks < 9000 ? 0 : 13);
    }
    _exit(12);  // no error at all
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0)
      << "10: no limit; 11: wrong message or a file left; 12: no error; 13: reported only at the end";
}

}  // namespace
}  // namespace quadtune
