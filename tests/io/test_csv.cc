// Rotor-command CSV: a good file loads with zero-order-hold lookup; each bad row is rejected with
// file, line and column.
#include <gtest/gtest.h>

#include <fstream>

#include "quadtune/io/csv.hpp"
#include "quadtune/core/strict_json.hpp"
#include "test_support.hpp"

namespace quadtune {
namespace {

std::string write_temp(const std::string& name, const std::string& content) {
  const std::string path = testing::TempDir() + "/" + name;
  std::ofstream(path) << content;
  return path;
}

const std::string kHeader = "time_s,omega1_radps,omega2_radps,omega3_radps,omega4_radps\n";

TEST(RotorCommandCsv, LoadsAndHoldsEachRowUntilTheNext) {
  const auto path = write_temp("good.csv", "# comment\n" + kHeader + "0,1,2,3,4\n0.5, 5, 6, 7, 8\r\n");
  const RotorCommandSchedule s = load_rotor_commands_csv(path);
  ASSERT_EQ(s.time_s.size(), 2u);
  EXPECT_EQ(s.at(0.0), Eigen::Vector4d(1, 2, 3, 4));
  EXPECT_EQ(s.at(0.4999), Eigen::Vector4d(1, 2, 3, 4));
  EXPECT_EQ(s.at(0.5), Eigen::Vector4d(5, 6, 7, 8));
  EXPECT_EQ(s.at(10.0), Eigen::Vector4d(5, 6, 7, 8));
  EXPECT_DOUBLE_EQ(s.end_time_s(), 0.5);
}

TEST(RotorCommandCsv, ShippedReplayLoads) {
  const RotorCommandSchedule s = load_rotor_commands_csv(test::source_path("problems/replays/x500_manoeuvre.csv"));
  EXPECT_DOUBLE_EQ(s.end_time_s(), 5.0);
}

std::string rejection(const std::string& content) {
  const auto path = write_temp("bad.csv", content);
  try {
    load_rotor_commands_csv(path);
  } catch (const InputError& e) {
    return std::string(e.what()).substr(path.size());
  }
  return "accepted";
}

TEST(RotorCommandCsv, RejectsBadRowsWithLineAndColumn) {
  EXPECT_EQ(rejection("time,w1,w2,w3,w4\n"),
            ": line 1: the header must be exactly \"time_s,omega1_radps,omega2_radps,omega3_radps,omega4_radps\"");
  EXPECT_EQ(rejection(kHeader + "0,1,2,3\n"), ": line 2: expected 5 columns, got 4");
  EXPECT_EQ(rejection(kHeader + "0,1,x,3,4\n"), ": line 2: column omega2_radps: \"x\" is not a finite number");
  EXPECT_EQ(rejection(kHeader + "0,1,nan,3,4\n"), ": line 2: column omega2_radps: \"nan\" is not a finite number");
  EXPECT_EQ(rejection(kHeader + "0,1,2,-3,4\n"), ": line 2: column omega3_radps: value -3 must be >= 0");
  EXPECT_EQ(rejection(kHeader + "0.1,1,2,3,4\n"), ": line 2: column time_s: the first row must be at time 0");
  EXPECT_EQ(rejection(kHeader + "0,1,2,3,4\n0,1,2,3,4\n"),
            ": line 3: column time_s: times must increase strictly (0 follows 0)");
  EXPECT_EQ(rejection(kHeader), ": no command rows after the header");
  EXPECT_EQ(rejection(""), ": no header line: the file is empty");
}

}  // namespace
}  // namespace quadtune
