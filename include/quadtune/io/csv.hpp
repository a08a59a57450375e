#pragma once
// CSV files: the rotor-command schedules users replay, the reference paths they fly, and the state
// traces quadtune writes. The input rules are docs/formats.md §10; numbers are written with
// std::to_chars, by default as printf's %.10g, or in full (the same run gives the same bytes).
#include <cstdio>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "quadtune/core/strict_json.hpp"
#include "quadtune/sim/open_loop.hpp"

namespace quadtune {

// ---- Reading (docs/formats.md §10.1) ----------------------------------------------------------

// At most this many data rows in a CSV input (an hour at 1 kHz and some margin): the loader stops
// and refuses at the next row, so memory stays bounded (about 48 bytes a rotor-command row).
inline constexpr long kMaxCsvRows = 4'000'000;
// The longest line a CSV input may hold, in bytes without its end (docs/formats.md §10.1): a file
// without line ends is refused at this length, not read whole.
inline constexpr std::size_t kMaxCsvLineBytes = 64 * 1024;
// An echoed cell is cut to this many bytes (then "…").
inline constexpr std::size_t kEchoedCellBytes = 40;

// One column of a time series: its header name and the closed range its values must lie in;
// `note` (may be empty) follows a range violation in the message, e.g. where the limit comes from.
struct CsvColumn {
  std::string name;
  Range range = Range::any();
  std::string note;
};

// The limits of a rotor-command file (docs/formats.md §10.2): speeds in the airframe's
// [speed_min, speed_max], and every row's time on the control grid of `control_rate_hz`.
struct RotorCommandLimits {
  double speed_min_radps = 0.0;
  double speed_max_radps = std::numeric_limits<double>::infinity();
  std::string airframe_file;  // named in the message of a speed out of range
  double control_rate_hz = 1000.0;
};

// Header: time_s,omega1_radps,omega2_radps,omega3_radps,omega4_radps (rotor numbering of
// runtime/rotor_layout.hpp). Times in [0, 3600], first 0, strictly increasing, each on a control
// tick (within kTickTolerance of a period, then the row takes effect at that tick, and no two rows
// on one tick); speeds finite decimal numbers in [speed_min, speed_max]. Any violation is an
// InputError naming file, line and column.
RotorCommandSchedule load_rotor_commands_csv(const std::string& path, const RotorCommandLimits& limits = {});

// A time series: header exactly the columns' names (the first is time_s), '#' comment lines and
// empty lines skipped, finite decimal numbers in each column's range, times from 0 strictly
// increasing, at most kMaxCsvRows rows. The rules of every CSV input (rotor commands, reference
// paths); errors name file, line and column.
struct TimeSeriesCsv {
  std::vector<double> time_s;
  std::vector<std::vector<double>> rows;  // the columns after time_s
};
// Consecutive times at least min_time_step_s apart, when it is positive.
TimeSeriesCsv read_time_series_csv(const std::string& path, const std::vector<CsvColumn>& columns,
                                   double min_time_step_s = 0.0);
// The least spacing of a reference path's rows: a spline's slopes and curvatures go as the rows'
// distance over their spacing and its square, so a spacing of a subnormal 5e-324 s made them
// infinite (found by fuzz_reference_csv); at 1 µs apart and 2e4 m they are 2e10 m/s and 1e17 m/s^2.
inline constexpr double kMinPathTimeStep = 1e-6;
// Columns by name: time_s in [0, 1e6] with rows at least kMinPathTimeStep apart, the others in
// [-1e4, 1e4] (a reference path's coordinates, docs/formats.md §2.2).
TimeSeriesCsv read_time_series_csv(const std::string& path, const std::vector<std::string>& columns);

// A CSV file quadtune wrote, read back (a trace, docs/formats.md §10.4), by the rules of every CSV
// input but three: the header is any list of distinct, non-empty names, the first time_s; a cell
// after time_s may also be nan, -nan, inf or -inf (what a trace writes for them, docs/formats.md
// §10.3); and there is no limit on the rows, which are not kept. on_header gets the names, then
// on_row each data row's values in the header's order; a file without data rows is refused.
void read_named_csv(const std::string& path, const std::function<void(const std::vector<std::string>&)>& on_header,
                    const std::function<void(const std::vector<double>&)>& on_row);

// ---- Writing (docs/formats.md §10.3) -----------------------------------------------------------

// ten_digits: printf's %.10g (the default of every trace; results/ are written so). full: the
// shortest text that reads back to the same double (std::to_chars without a precision).
enum class NumberFormat { ten_digits, full };
NumberFormat parse_number_format(const std::string& text);  // "10" or "full"; std::invalid_argument otherwise

// Appends x to out ("-0" printed as "0"), without streams or locale.
void append_number(std::string& out, double x, NumberFormat format = NumberFormat::ten_digits);
std::string format_number(double x);  // %.10g
std::string csv_line(const std::vector<double>& row);
std::string csv_header(const std::vector<std::string>& columns);
// A header and its rows, each row as wide as the header.
std::string csv_text(const std::vector<std::string>& columns, const std::vector<std::vector<double>>& rows);

// Rows of numbers, written as they come. To a string (text()), or to a file: whole or not at all,
// as write_file_atomically (io/output_files.hpp): the rows go to a temporary beside `path`, flushed
// every 64 KiB, and commit() renames it into place; destroyed without commit(), the temporary is
// removed. Memory: the buffer only, whatever the number of rows.
class CsvWriter {
 public:
  explicit CsvWriter(NumberFormat format = NumberFormat::ten_digits);              // to text()
  CsvWriter(const std::string& path, NumberFormat format = NumberFormat::ten_digits);  // to a file
  ~CsvWriter();
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;

  void header(const std::vector<std::string>& columns);
  void row(const double* values, std::size_t n);
  void row(const std::vector<double>& values) { row(values.data(), values.size()); }
  void commit();  // file mode: flush, close, rename
  const std::string& text() const {  // cuts the room row() keeps past the text (one caller at a time)
    buffer_.resize(size_);
    return buffer_;
  }

 private:
  void flush();
  NumberFormat format_;
  mutable std::string buffer_;  // the text is [0, size_), row() writes past it
  std::size_t size_ = 0;
  std::string path_, tmp_;
  std::FILE* file_ = nullptr;
};

// ---- Open-loop traces (docs/formats.md §10.4) ------------------------------------------

// The trace's columns (time_s, the state columns, cmd1_radps..cmd4_radps) and one sample's row.
std::vector<std::string> open_loop_trace_columns();
void open_loop_trace_row(double t, const PlantState<double>& x, const Eigen::Vector4d& cmd, std::vector<double>& row);
// The state trace of an open-loop flight kept in memory (tests; the replay streams it).
std::string open_loop_trace_csv(const OpenLoopTrace& trace);

// Column names and values of one state, in trace order.
std::vector<std::string> state_trace_columns();
void append_state_columns(const PlantState<double>& x, std::vector<double>& row);
double* write_state_columns(const PlantState<double>& x, double* out);  // the same at out; returns the end

}  // namespace quadtune
