// CSV inputs (docs/formats.md §10.1, §10.2): a good file loads; each rule of the list refuses a bad
// file with file, line and column; what is accepted (CRLF, comments, underflow) is accepted. And the
// writer (§10.3): %.10g bytes by default, round-trip with "full", a file whole or not at all.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <unistd.h>

#include "quadtune/core/strict_json.hpp"
#include "quadtune/io/csv.hpp"
#include "test_support.hpp"

namespace quadtune {
namespace {

using test::write_temp_file;

const std::string kHeader = "time_s,omega1_radps,omega2_radps,omega3_radps,omega4_radps\n";

RotorCommandLimits x500_limits(double rate_hz = 1000.0) {
  RotorCommandLimits limits;
  limits.speed_min_radps = 0.0;
  limits.speed_max_radps = 1000.0;
  limits.airframe_file = "x500.json";
  limits.control_rate_hz = rate_hz;
  return limits;
}

TEST(RotorCommandCsv, LoadsAndHoldsEachRowUntilTheNext) {
  const auto path = write_temp_file("good.csv", "# comment\n" + kHeader + "0,1,2,3,4\n\n0.5, 5, 6, 7, 8\r\n+1.5e0,9,10,11,12\r\n");
  const RotorCommandSchedule s = load_rotor_commands_csv(path, x500_limits());
  ASSERT_EQ(s.time_s.size(), 3u);
  EXPECT_EQ(s.at_tick(0, 1000.0), Eigen::Vector4d(1, 2, 3, 4));
  EXPECT_EQ(s.at_tick(499, 1000.0), Eigen::Vector4d(1, 2, 3, 4));
  EXPECT_EQ(s.at_tick(500, 1000.0), Eigen::Vector4d(5, 6, 7, 8));
  EXPECT_EQ(s.at_tick(1499, 1000.0), Eigen::Vector4d(5, 6, 7, 8));
  EXPECT_EQ(s.at_tick(1500, 1000.0), Eigen::Vector4d(9, 10, 11, 12));
  EXPECT_EQ(s.at_tick(100000, 1000.0), Eigen::Vector4d(9, 10, 11, 12));
  EXPECT_DOUBLE_EQ(s.end_time_s(), 1.5);
}

TEST(RotorCommandCsv, ShippedReplaysLoad) {
  const RotorCommandSchedule s = load_rotor_commands_csv(test::source_path("problems/replays/x500_manoeuvre.csv"), x500_limits());
  EXPECT_DOUBLE_EQ(s.end_time_s(), 5.0);
  EXPECT_EQ(s.time_s.size(), 12u);
}

std::string rejection(const std::string& content, const RotorCommandLimits& limits = x500_limits()) {
  const std::string path = write_temp_file("bad.csv", content);
  const std::string message = test::rejection([&] { load_rotor_commands_csv(path, limits); }, path);
  std::remove(path.c_str());
  return message;
}

TEST(RotorCommandCsv, RefusesBadFilesWithLineAndColumn) {
  EXPECT_EQ(rejection(""), ": no header line: the file is empty");
  EXPECT_EQ(rejection("# only a comment\n\n"), ": no header line: the file is empty");
  EXPECT_EQ(rejection(kHeader), ": no command rows after the header");
  EXPECT_EQ(rejection("time,w1,w2,w3,w4\n"),
            ": line 1: the header must be exactly \"time_s,omega1_radps,omega2_radps,omega3_radps,omega4_radps\"");
  EXPECT_EQ(rejection(kHeader + "0,1,2,3\n"), ": line 2: expected 5 columns, got 4");
  EXPECT_EQ(rejection(kHeader + "0,1,2,3,4,\n"), ": line 2: expected 5 columns, got 6");
  EXPECT_EQ(rejection(kHeader + "0,1,x,3,4\n"), ": line 2: column omega2_radps: \"x\" is not a finite number");
  EXPECT_EQ(rejection(kHeader + "0,1,,3,4\n"), ": line 2: column omega2_radps: \"\" is not a finite number");
  EXPECT_EQ(rejection(kHeader + "0,1,2,-3,4\n"),
            ": line 2: column omega3_radps: value -3 is out of range: must be in [0, 1000] (the rotor speed limits "
            "speed_min_radps, speed_max_radps of x500.json)");
  EXPECT_EQ(rejection(kHeader + "0,1,2,3,1e300\n"),
            ": line 2: column omega4_radps: value 1e300 is out of range: must be in [0, 1000] (the rotor speed limits "
            "speed_min_radps, speed_max_radps of x500.json)");
  EXPECT_EQ(rejection(kHeader + "0,1000.0001,2,3,4\n").substr(0, 58),
            ": line 2: column omega1_radps: value 1000.0001 is out of r");
  EXPECT_EQ(rejection(kHeader + "0.1,1,2,3,4\n"), ": line 2: column time_s: the first row must be at time 0");
  EXPECT_EQ(rejection(kHeader + "0,1,2,3,4\n0,1,2,3,4\n"),
            ": line 3: column time_s: times must increase strictly (0 follows 0)");
  EXPECT_EQ(rejection(kHeader + "0,1,2,3,4\n0.5,1,2,3,4\n# c\n0.25,1,2,3,4\n"),
            ": line 5: column time_s: times must increase strictly (0.25 follows 0.5)");
  EXPECT_EQ(rejection(kHeader + "0,1,2,3,4\n3601,1,2,3,4\n"),
            ": line 3: column time_s: value 3601 is out of range: must be in [0, 3600] (a row after the longest flight "
            "never takes effect)");
}

TEST(RotorCommandCsv, RefusesEveryNonDecimalFormStrtodTakes) {
  for (const std::string cell : {"0x2F5", "0X2f5", "-0x1", "0x1p3", "0x1.8p1", "inf", "-inf", "infinity", "INF", "nan",
                                 "NaN", "nan(0)", "1e400", "-1e400", "1e", "1e+", ".", "-", "+", "1.2.3", "1,5", "1 2",
                                 "1_000", "١"}) {
    const std::string row = "0,1," + cell + ",3,4\n";
    const std::string got = rejection(kHeader + row);
    EXPECT_EQ(got.rfind(": line 2: ", 0), 0u) << cell << ": " << got;
    if (cell == "1,5") continue;  // a comma splits the cell: a column count error
    EXPECT_NE(got.find("is not a finite number"), std::string::npos) << cell << ": " << got;
  }
  EXPECT_EQ(rejection(kHeader + "0,1,0x2F5,3,4\n"),
            ": line 2: column omega2_radps: \"0x2F5\" is not a finite number: hexadecimal is not accepted, write it in "
            "decimal (e.g. 757.5 or 7.575e2)");
  EXPECT_EQ(rejection(kHeader + "0,1,2,3,inf\n"), ": line 2: column omega4_radps: \"inf\" is not a finite number");
}

TEST(RotorCommandCsv, AcceptsEveryDecimalForm) {
  const auto path = write_temp_file("forms.csv", kHeader + "0,1,+2,.5,4.\n0.001,1e2,1E+2,2.5e-1,1e-400\n");
  const RotorCommandSchedule s = load_rotor_commands_csv(path, x500_limits());
  EXPECT_EQ(s.speed_radps[0], Eigen::Vector4d(1, 2, 0.5, 4));
  EXPECT_EQ(s.speed_radps[1], Eigen::Vector4d(100, 100, 0.25, 0));  // an underflow reads as 0
}

TEST(RotorCommandCsv, ByteOrderMarkAndLineEndings) {
  EXPECT_EQ(rejection("\xEF\xBB\xBF" + kHeader + "0,1,2,3,4\n"),
            ": line 1: UTF-8 byte-order mark at the start of the file: save it without BOM (plain UTF-8 or ASCII)");
  // CRLF is accepted (above); a lone CR (classic Mac line endings) is refused.
  EXPECT_EQ(rejection("time_s,omega1_radps,omega2_radps,omega3_radps,omega4_radps\r0,1,2,3,4\r"),
            ": line 1: a carriage return inside the line: line endings must be LF or CRLF");
  const auto crlf = write_temp_file("crlf.csv", "# c\r\ntime_s,omega1_radps,omega2_radps,omega3_radps,omega4_radps\r\n0,1,2,3,4\r\n");
  EXPECT_EQ(load_rotor_commands_csv(crlf, x500_limits()).speed_radps.at(0), Eigen::Vector4d(1, 2, 3, 4));
}

TEST(RotorCommandCsv, AHugeCellIsCutInTheMessage) {
  const std::string cell(60000, '7');  // within a line's limit, kMaxCsvLineBytes
  const std::string got = rejection(kHeader + "0,1,2,3," + cell + "x\n");
  EXPECT_EQ(got, ": line 2: column omega4_radps: \"" + std::string(40, '7') + "…\" (60001 bytes) is not a finite number");
  // Sixty thousand digits overflow a double; "2000.000…" is a number out of range.
  EXPECT_EQ(rejection(kHeader + "0,1,2,3," + cell + "\n"),
            ": line 2: column omega4_radps: \"" + std::string(40, '7') + "…\" (60000 bytes) is not a finite number");
  EXPECT_EQ(rejection(kHeader + "0,1,2,3,2000." + std::string(60000, '0') + "\n"),
            ": line 2: column omega4_radps: value 2000." + std::string(35, '0') +
                "… is out of range: must be in [0, 1000] (the rotor speed limits speed_min_radps, speed_max_radps of "
                "x500.json)");
}

// The row → tick mapping (§10.2): a row takes effect at the tick nearest its time when within 1e-3 of
// a period of it; farther off the grid, or two rows on one tick, is refused naming the line.
TEST(RotorCommandCsv, EachRowFallsOnAControlTick) {
  const auto late = write_temp_file("late.csv", kHeader + "0,1,1,1,1\n0.0010004,2,2,2,2\n0.002,3,3,3,3\n");
  const RotorCommandSchedule s = load_rotor_commands_csv(late, x500_limits());
  EXPECT_EQ(s.at_tick(0, 1000.0), Eigen::Vector4d::Constant(1));
  EXPECT_EQ(s.at_tick(1, 1000.0), Eigen::Vector4d::Constant(2));  // 0.4 us late: tick 1, not 2
  EXPECT_EQ(s.at_tick(2, 1000.0), Eigen::Vector4d::Constant(3));
  const auto early = write_temp_file("early.csv", kHeader + "0,1,1,1,1\n0.0009996,2,2,2,2\n");
  EXPECT_EQ(load_rotor_commands_csv(early, x500_limits()).at_tick(1, 1000.0), Eigen::Vector4d::Constant(2));
  EXPECT_EQ(s.at_tick(0, 1000.0), Eigen::Vector4d::Constant(1));

  EXPECT_EQ(rejection(kHeader + "0,1,1,1,1\n0.0015,2,2,2,2\n"),
            ": line 3: column time_s: 0.0015 s is 0.5 of a control period after tick 1 at 1000 Hz: each row's time "
            "must be a whole number of periods k / rate (within 0.001 of a period); resample the file or choose --rate");
  EXPECT_EQ(rejection(kHeader + "0,1,1,1,1\n0.0010011,2,2,2,2\n").substr(0, 42), ": line 3: column time_s: 0.0010011 s is 0.");
  EXPECT_EQ(rejection(kHeader + "0,1,1,1,1\n0.0015,2,2,2,2\n", x500_limits(2000.0)), "accepted");
  EXPECT_EQ(rejection(kHeader + "0,1,1,1,1\n# c\n0.001,2,2,2,2\n0.0010005,3,3,3,3\n"),
            ": line 5: column time_s: 0.0010005 s falls on control tick 1 as line 4 does: one row per tick at 1000 Hz");
  // 300 Hz: times written with 10 significant digits stay on the grid.
  const auto thirds = write_temp_file("thirds.csv", kHeader + "0,1,1,1,1\n0.003333333333,2,2,2,2\n3000.003333,3,3,3,3\n");
  EXPECT_EQ(load_rotor_commands_csv(thirds, x500_limits(300.0)).time_s.size(), 3u);
}

// What reading `content` as a reference path CSV gives: "accepted", or the refusal after the path.
std::string path_refusal(const std::string& content) {
  const auto path = write_temp_file("path.csv", content);
  try {
    read_time_series_csv(path, std::vector<std::string>{"time_s", "x_m", "y_m", "z_m"});
  } catch (const InputError& e) {
    return std::string(e.what()).substr(path.size());
  }
  return "accepted";
}

TEST(TimeSeriesCsv, ReferenceCoordinatesAndTimesHaveRanges) {
  const std::string header = "time_s,x_m,y_m,z_m\n";
  EXPECT_EQ(path_refusal(header + "0,0,0,0\n1,10000,-10000,1\n"), "accepted");
  EXPECT_EQ(path_refusal(header + "0,0,0,0\n1,10000.5,0,1\n"),
            ": line 3: column x_m: value 10000.5 is out of range: must be in [-10000, 10000]");
  EXPECT_EQ(path_refusal(header + "0,0,-1e5,0\n"), ": line 2: column y_m: value -1e5 is out of range: must be in [-10000, 10000]");
  EXPECT_EQ(path_refusal(header + "0,0,0,0\n2e6,0,0,0\n"),
            ": line 3: column time_s: value 2e6 is out of range: must be in [0, 1000000]");
  EXPECT_EQ(path_refusal("\xEF\xBB\xBF" + header).substr(0, 40), ": line 1: UTF-8 byte-order mark at the s");
  // Rows at least kMinPathTimeStep (1 µs) apart: fuzz_reference_csv's finding, a subnormal spacing.
  EXPECT_EQ(path_refusal(header + "0,0,1,0e30\n5e-324,0,0,1\n1,1,0.5,3.25e2\n"),
            ": line 3: column time_s: rows must be at least 1e-06 s apart (5e-324 follows 0)");
  EXPECT_EQ(path_refusal(header + "0,0,0,0\n1,0,0,0\n1.0000009,0,0,0\n"),
            ": line 4: column time_s: rows must be at least 1e-06 s apart (1.0000009 follows 1)");
  EXPECT_EQ(path_refusal(header + "0,0,0,0\n0.000001,1,0,0\n1,0,0,0\n"), "accepted");
}

// A line of kMaxCsvLineBytes loads (as far as its cells go); one byte more, or a file with no line
// end at all, is refused at that line once the limit is read, not read whole.
TEST(TimeSeriesCsv, RefusesALineLongerThanTheLimit) {
  const std::string header = "time_s,x_m,y_m,z_m\n", rows = "0,0,0,0\n1,0,0,0\n";
  const std::string limit = "longer than " + std::to_string(kMaxCsvLineBytes) +
                            " bytes, the limit of a line of a CSV input (docs/formats.md §10.1)";
  const std::string comment = "#" + std::string(kMaxCsvLineBytes - 1, 'c');  // exactly at the limit
  EXPECT_EQ(path_refusal(header + comment + "\n" + rows), "accepted");
  EXPECT_EQ(path_refusal(header + comment + "\r\n" + rows), ": line 2: " + limit) << "the CR is a byte of the line";
  EXPECT_EQ(path_refusal(header + comment + "c\n" + rows), ": line 2: " + limit);
  EXPECT_EQ(path_refusal(header + rows + "2," + std::string(3 * kMaxCsvLineBytes, '0')), ": line 4: " + limit);
  EXPECT_EQ(path_refusal(header + rows + "2,0,0,0"), "accepted") << "a last line without its end";
}

// kMaxCsvRows data rows load; the next is refused at its line (kMaxCsvRows + 2: the header is line
// 1), so memory stays bounded.
TEST(TimeSeriesCsv, RefusesMoreRowsThanTheLimit) {
  const std::string path = test::temp_path("many.csv");
  {
    std::FILE* f = std::fopen(path.c_str(), "wb");
    ASSERT_NE(f, nullptr);
    std::fputs("time_s,x_m,y_m,z_m\n", f);
    for (long i = 0; i <= kMaxCsvRows; ++i) std::fprintf(f, "%ld.%ld,0,0,0\n", i / 10, i % 10);
    std::fclose(f);
  }
  try {
    read_time_series_csv(path, std::vector<std::string>{"time_s", "x_m", "y_m", "z_m"});
    ADD_FAILURE() << "a file of kMaxCsvRows + 1 rows was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), path + ": line " + std::to_string(kMaxCsvRows + 2) + ": more than " +
                                         std::to_string(kMaxCsvRows) +
                                         " data rows, the limit of a CSV input (docs/formats.md §10.1)");
  }
  std::remove(path.c_str());
}

// ---- Reading a trace back (§10.3) ----

TEST(NamedCsv, ReadsAnyHeaderAndNonFiniteCellsAfterTheTime) {
  const std::string path = write_temp_file("trace.csv", "# a trace\ntime_s,b,a\n0,1,nan\n0.001,-inf,2\n0.002,-nan,inf\n");
  std::vector<std::string> names;
  std::vector<std::vector<double>> rows;
  read_named_csv(path, [&](const std::vector<std::string>& n) { names = n; },
                 [&](const std::vector<double>& v) { rows.push_back(v); });
  EXPECT_EQ(names, (std::vector<std::string>{"time_s", "b", "a"}));
  ASSERT_EQ(rows.size(), 3u);
  constexpr double kInf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(rows[0][1], 1.0);
  EXPECT_TRUE(std::isnan(rows[0][2]));
  EXPECT_EQ(rows[1][0], 0.001);
  EXPECT_EQ(rows[1][1], -kInf);
  EXPECT_TRUE(std::isnan(rows[2][1]));
  EXPECT_EQ(rows[2][2], kInf);
}

// What a trace writes reads back: every kind of value, in both number formats.
TEST(NamedCsv, ReadsBackWhatCsvWriterWrites) {
  constexpr double kInf = std::numeric_limits<double>::infinity(), kNaN = std::numeric_limits<double>::quiet_NaN();
  const std::vector<double> values = {-0.0, 1e-300, -2.5e-7, 757.5, 1.0 / 3.0, 1e22, kInf, -kInf, kNaN, -kNaN};
  for (const NumberFormat format : {NumberFormat::ten_digits, NumberFormat::full}) {
    const std::string path = test::temp_path("written.csv");
    CsvWriter w(path, format);
    w.header({"time_s", "x"});
    for (std::size_t k = 0; k < values.size(); ++k) w.row({0.001 * static_cast<double>(k), values[k]});
    w.commit();
    std::size_t k = 0;
    read_named_csv(path, [](const std::vector<std::string>&) {}, [&](const std::vector<double>& v) {
      std::string text;
      append_number(text, values[k], format);
      if (std::isnan(values[k])) {
        EXPECT_TRUE(std::isnan(v[1])) << text;
      } else {
        EXPECT_EQ(format_number(v[1]), format_number(values[k])) << text;
        if (format == NumberFormat::full) {
          EXPECT_EQ(v[1], values[k]) << text;
        }
      }
      ++k;
    });
    EXPECT_EQ(k, values.size());
  }
}

TEST(NamedCsv, RefusesWhatNoTraceHolds) {
  const auto refused = [](const std::string& text) {
    const std::string path = write_temp_file("bad_trace.csv", text);
    return test::rejection([&] { read_named_csv(path, [](const auto&) {}, [](const auto&) {}); }, path);
  };
  EXPECT_EQ(refused("time_s,a\n0,1\n0.5,2\n"), "accepted");
  EXPECT_EQ(refused("time_s,a,a\n0,1,2\n"), ": line 1: the header repeats the column a");
  EXPECT_EQ(refused("time_s,,a\n0,1,2\n"), ": line 1: the header has an empty column name");
  EXPECT_EQ(refused("t,a\n0,1\n"), ": line 1: the header's first column must be time_s");
  EXPECT_EQ(refused("time_s,a\n"), ": no data rows after the header");
  EXPECT_EQ(refused(""), ": no header line: the file is empty");
  EXPECT_EQ(refused("time_s,a\n0,1,2\n"), ": line 2: expected 2 columns, got 3");
  EXPECT_EQ(refused("time_s,a\n0,1\n0.1,1.2.3\n"), ": line 3: column a: \"1.2.3\" is not a number");
  EXPECT_EQ(refused("time_s,a\n0,1\n0.1,NaN\n"), ": line 3: column a: \"NaN\" is not a number");
  EXPECT_EQ(refused("time_s,a\n0,1\nnan,1\n"), ": line 3: column time_s: \"nan\" is not a finite number");
  EXPECT_EQ(refused("time_s,a\n0,1\n0,1\n"), ": line 3: column time_s: times must increase strictly (0 follows 0)");
}

// ---- Writing (§10.3) ----

TEST(CsvWriter, TenDigitsAreThoseOfPrintf) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> mantissa(-10.0, 10.0);
  std::uniform_int_distribution<int> exponent(-320, 300);
  for (int i = 0; i < 100000; ++i) {
    const double x = i < 10 ? std::vector<double>{0.0, -0.0, 1.0, 0.1, 1e-5, 123456789012.0, 5e-324, 1e300, -2.5, 757.5}[i]
                            : mantissa(rng) * std::pow(10.0, exponent(rng));
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.10g", x == 0.0 ? 0.0 : x);
    ASSERT_EQ(format_number(x), buf) << x;
  }
  EXPECT_EQ(format_number(-0.0), "0");
  constexpr double kInf = std::numeric_limits<double>::infinity(), kNaN = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(format_number(kInf), "inf");
  EXPECT_EQ(format_number(-kInf), "-inf");
  EXPECT_EQ(format_number(kNaN), "nan");
  EXPECT_EQ(format_number(-kNaN), "-nan");
}

// CsvWriter::row writes its numbers in place in its buffer: its rows are the numbers of
// format_number (and printf's), whatever the row's width and the mix of forms and signs in it; the
// same for NumberFormat::full.
TEST(CsvWriter, RowsAreTheNumbersOfFormatNumber) {
  std::vector<double> pool = {0.0, -0.0, 1.0, -1.0, 0.1, 1e-5, -1e-5, 1e-4, 9.9999999995e-5, 0.00012345,
                              123456789.5, 1234567890.5,  // ties of the tenth digit
                              9999999999.0, 9999999999.5, 1e10, -1e10, 1e-12, 9.99999999e-13, 5e-324, -1e300,
                              1e22, 12.5, -757.5, 2.5e-7, -9.99999999951e-8, 4.765080855,
                              std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
                              std::numeric_limits<double>::quiet_NaN()};
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> unit(1.0, 10.0);
  std::uniform_int_distribution<int> exponent(-14, 12);
  for (int i = 0; i < 3000; ++i) pool.push_back((i % 3 ? 1.0 : -1.0) * unit(rng) * std::pow(10.0, exponent(rng)));
  for (const NumberFormat format : {NumberFormat::ten_digits, NumberFormat::full}) {
    for (const std::size_t width : {1, 2, 3, 53, 54, 63, 64, 65, 127, 128, 129, 200}) {
      CsvWriter w(format);
      std::string expected;
      std::vector<double> row(width);
      for (std::size_t r = 0; r < 40; ++r) {
        for (std::size_t c = 0; c < width; ++c) {
          const double x = pool[(r * width + c * 7) % pool.size()];
          row[c] = x;
          if (c) expected += ',';
          append_number(expected, x, format);
          if (format == NumberFormat::ten_digits && std::isfinite(x)) {
            char buf[40];
            std::snprintf(buf, sizeof buf, "%.10g", x == 0.0 ? 0.0 : x);
            ASSERT_EQ(format_number(x), buf) << std::hexfloat << x;
          }
        }
        expected += '\n';
        w.row(row);
      }
      ASSERT_EQ(w.text(), expected) << "width " << width;
    }
  }
}

// text() in the middle of the rows is the text so far; the rows after it follow it.
TEST(CsvWriter, TextBetweenRowsIsTheTextSoFar) {
  CsvWriter w;
  w.header({"a", "b", "c"});
  w.row({1.5, -2.0, 1e-7});
  const std::string first = w.text();
  EXPECT_EQ(first, "a,b,c\n1.5,-2,1e-07\n");
  w.row({0.25, 0.0, 123456.789});
  EXPECT_EQ(w.text(), first + "0.25,0,123456.789\n");
  w.row(nullptr, 0);  // a row of no numbers: an empty line
  EXPECT_EQ(w.text(), first + "0.25,0,123456.789\n\n");
  w.row({-3.0});
  w.header({"d"});  // a header after rows follows them
  w.row({4.0});
  EXPECT_EQ(w.text(), first + "0.25,0,123456.789\n\n-3\nd\n4\n");
}

TEST(CsvWriter, FullPrecisionReadsBackToTheSameDouble) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> mantissa(-10.0, 10.0);
  std::uniform_int_distribution<int> exponent(-300, 300);
  bool some_differ = false;
  for (int i = 0; i < 100000; ++i) {
    const double x = mantissa(rng) * std::pow(10.0, exponent(rng));
    std::string full;
    append_number(full, x, NumberFormat::full);
    ASSERT_EQ(std::strtod(full.c_str(), nullptr), x) << full;
    some_differ |= std::strtod(format_number(x).c_str(), nullptr) != x;
  }
  EXPECT_TRUE(some_differ);  // %.10g does not round-trip: full is another format
  EXPECT_EQ(parse_number_format("10"), NumberFormat::ten_digits);
  EXPECT_EQ(parse_number_format("full"), NumberFormat::full);
  EXPECT_THROW(parse_number_format("17"), std::invalid_argument);
}

TEST(CsvWriter, AFileIsWholeOrNotThere) {
  const std::string path = test::temp_path("writer.csv");
  std::remove(path.c_str());
  CsvWriter text;
  {
    CsvWriter file(path);
    text.header({"a", "b"});
    file.header({"a", "b"});
    for (int i = 0; i < 200000; ++i) {  // several MiB: the file is flushed many times
      const std::vector<double> row = {i * 0.1, -i / 3.0};
      text.row(row);
      file.row(row);
    }
    EXPECT_FALSE(std::filesystem::exists(path));
    // flushed as the rows come: the temporary holds most of them already (memory: the buffer only)
    EXPECT_GE(std::filesystem::file_size(path + ".tmp." + std::to_string(::getpid())), 2u << 20);
    file.commit();
  }
  std::ifstream in(path, std::ios::binary);
  const std::string written((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_GT(written.size(), 2u << 20);
  EXPECT_EQ(written.size(), text.text().size());
  EXPECT_TRUE(written == text.text()) << "the file is not the text";  // (no diff of megabytes)
  EXPECT_EQ(text.text(), csv_header({"a", "b"}) + text.text().substr(4));

  const std::string abandoned = test::temp_path("abandoned.csv");
  std::remove(abandoned.c_str());
  {
    CsvWriter file(abandoned);
    file.header({"a"});
    for (int i = 0; i < 200000; ++i) file.row({1.0 * i});
  }  // no commit: an exception left the flight
  EXPECT_FALSE(std::filesystem::exists(abandoned));
  EXPECT_FALSE(std::filesystem::exists(abandoned + ".tmp." + std::to_string(::getpid())));  // its temporary
}

}  // namespace
}  // namespace quadtune
