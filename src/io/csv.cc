#include "quadtune/io/csv.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string_view>
#include <system_error>
#include <unistd.h>

namespace quadtune {

namespace {

const std::vector<std::string> kCommandColumns = {"time_s", "omega1_radps", "omega2_radps", "omega3_radps",
                                                  "omega4_radps"};

std::string_view trim(std::string_view s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string_view::npos) return {};
  const auto e = s.find_last_not_of(" \t");
  return s.substr(b, e - b + 1);
}

void split(std::string_view line, std::vector<std::string_view>& cells) {
  cells.clear();
  std::size_t start = 0;
  for (;;) {
    const auto comma = line.find(',', start);
    cells.push_back(trim(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
}

// A cell as the messages show it: at most kEchoedCellBytes bytes (not cutting a UTF-8 sequence),
// then "…".
std::string cut(std::string_view cell) {
  if (cell.size() <= kEchoedCellBytes) return std::string(cell);
  std::size_t n = kEchoedCellBytes;
  while (n > 0 && (static_cast<unsigned char>(cell[n]) & 0xC0) == 0x80) --n;
  return std::string(cell.substr(0, n)) + "…";
}
// The cell quoted, and its length when cut: "0.0000…" (10485760 bytes).
std::string quoted(std::string_view cell) {
  std::string q = "\"";
  q += cut(cell);
  q += '"';
  if (cell.size() > kEchoedCellBytes) q += " (" + std::to_string(cell.size()) + " bytes)";
  return q;
}

bool is_digit(char c) { return c >= '0' && c <= '9'; }

// Decimal notation only (docs/formats.md §10.1): [+-] digits [. digits] [(e|E) [+-] digits], at
// least one digit before the exponent. What else std::strtod takes (hexadecimal "0x2F5", hex
// floats, "inf", "infinity", "nan") is refused.
bool is_decimal(std::string_view s) {
  std::size_t i = 0, digits = 0;
  if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
  for (; i < s.size() && is_digit(s[i]); ++i) ++digits;
  if (i < s.size() && s[i] == '.')
    for (++i; i < s.size() && is_digit(s[i]); ++i) ++digits;
  if (digits == 0) return false;
  if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
    ++i;
    if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
    std::size_t exponent_digits = 0;
    for (; i < s.size() && is_digit(s[i]); ++i) ++exponent_digits;
    if (exponent_digits == 0) return false;
  }
  return i == s.size();
}

// The cell's value, or nullopt when it is not a finite decimal number (an overflow included; an
// underflow reads as the nearest double, 0 or subnormal).
std::optional<double> parse_decimal(std::string_view s) {
  if (!is_decimal(s)) return std::nullopt;
  const char* first = s.data() + (s[0] == '+' ? 1 : 0);
  double v = 0.0;
  const auto [end, ec] = std::from_chars(first, s.data() + s.size(), v);
  if (ec == std::errc::result_out_of_range) {
    v = std::strtod(std::string(s).c_str(), nullptr);  // +-HUGE_VAL on overflow, the rounded value on underflow
  } else if (ec != std::errc() || end != s.data() + s.size()) {
    return std::nullopt;
  }
  if (!std::isfinite(v)) return std::nullopt;
  return v;
}

// What a trace writes for a number that is not finite (std::to_chars, docs/formats.md §10.3).
std::optional<double> parse_non_finite(std::string_view s) {
  if (s == "nan" || s == "-nan") return std::numeric_limits<double>::quiet_NaN();
  if (s == "inf") return std::numeric_limits<double>::infinity();
  if (s == "-inf") return -std::numeric_limits<double>::infinity();
  return std::nullopt;
}

std::string column_names(const std::vector<CsvColumn>& columns) {
  std::string out;
  for (std::size_t i = 0; i < columns.size(); ++i) out += (i ? "," : "") + columns[i].name;
  return out;
}

// What a reader checks beyond the rules every CSV file is read by (docs/formats.md §10.1).
struct CsvRules {
  double min_time_step_s = 0.0;  // consecutive times at least this far apart, when positive
  long max_rows = kMaxCsvRows;
  bool non_finite = false;  // nan, -nan, inf and -inf are numbers too after time_s (a trace read back)
};

// The value of the cell in `column`, or fail(message). A non-finite value, where accepted, is in
// any range.
template <typename Fail>
double cell_value(std::string_view cell, const CsvColumn& column, bool non_finite, Fail&& fail) {
  std::optional<double> v = parse_decimal(cell);
  if (!v && non_finite) {
    v = parse_non_finite(cell);
    if (v) return *v;
  }
  if (!v) {
    std::string message = "column " + column.name + ": " + quoted(cell) +
                          (non_finite ? " is not a number" : " is not a finite number");
    std::string_view unsigned_cell = cell;
    if (!unsigned_cell.empty() && (unsigned_cell[0] == '+' || unsigned_cell[0] == '-')) unsigned_cell.remove_prefix(1);
    if (unsigned_cell.size() > 1 && unsigned_cell[0] == '0' && (unsigned_cell[1] == 'x' || unsigned_cell[1] == 'X'))
      message += ": hexadecimal is not accepted, write it in decimal (e.g. 757.5 or 7.575e2)";
    fail(message);
  }
  if (!column.range.contains(*v))
    fail("column " + column.name + ": value " + cut(cell) + " is out of range: " + column.range.describe() +
         (column.note.empty() ? "" : " " + column.note));
  return *v;
}

// The next line of `in` into `line` (without its '\n'), or false at the end of the file; a line
// longer than kMaxCsvLineBytes is fail()ed once that many bytes have been read.
template <typename Fail>
bool next_line(std::istream& in, std::string& line, Fail&& fail) {
  line.resize(kMaxCsvLineBytes + 1);
  in.getline(line.data(), static_cast<std::streamsize>(line.size()));
  const auto read = static_cast<std::size_t>(in.gcount());
  if (in.fail() && !in.eof() && read == line.size() - 1)  // filled the buffer before any '\n'
    fail("longer than " + std::to_string(kMaxCsvLineBytes) + " bytes, the limit of a line of a CSV input "
         "(docs/formats.md §10.1)");
  if (read == 0 && in.eof()) return false;
  line.resize(in.eof() ? read : read - 1);  // the '\n' is counted when it was read
  in.clear(in.eof() ? std::ios::eofbit : std::ios::goodbit);
  return true;
}

// Reads `path` row by row (docs/formats.md §10.1): on_header(cells, fail) checks the header's
// cells and returns the columns, then on_row(line, values, fail) gets each data row's values.
// Every rule of the format is checked here; the callbacks add the caller's own.
template <typename OnHeader, typename OnRow>
void parse_time_series(const std::string& path, const CsvRules& rules, OnHeader&& on_header, OnRow&& on_row) {
  require_regular_file(path);  // a directory or FIFO: a message, never a block
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open the file");
  std::string line;
  long line_number = 0, rows = 0;
  double previous_time = 0.0;
  auto fail = [&](const std::string& message) {
    throw InputError(path + ": line " + std::to_string(line_number) + ": " + message);
  };
  std::vector<CsvColumn> columns;  // empty until the header
  std::vector<std::string_view> cells;
  std::vector<double> values;
  while (true) {
    ++line_number;
    if (!next_line(in, line, fail)) break;
    if (line_number == 1 && line.rfind("\xEF\xBB\xBF", 0) == 0)
      fail("UTF-8 byte-order mark at the start of the file: save it without BOM (plain UTF-8 or ASCII)");
    if (!line.empty() && line.back() == '\r') line.pop_back();  // CRLF line endings
    if (line.find('\r') != std::string::npos)
      fail("a carriage return inside the line: line endings must be LF or CRLF");
    std::string_view text = line;
    if (trim(text).empty() || text[0] == '#') continue;
    split(text, cells);
    if (columns.empty()) {
      columns = on_header(cells, fail);
      values.resize(columns.size());
      continue;
    }
    if (++rows > rules.max_rows)
      fail("more than " + std::to_string(rules.max_rows) + " data rows, the limit of a CSV input (docs/formats.md §10.1)");
    const std::size_t n = columns.size();
    if (cells.size() != n) fail("expected " + std::to_string(n) + " columns, got " + std::to_string(cells.size()));
    for (std::size_t c = 0; c < n; ++c) values[c] = cell_value(cells[c], columns[c], rules.non_finite && c > 0, fail);
    if (rows == 1 && values[0] != 0.0) fail("column time_s: the first row must be at time 0");
    if (rows > 1 && values[0] <= previous_time)
      fail("column time_s: times must increase strictly (" + cut(cells[0]) + " follows " + format_number(previous_time) +
           ")");
    if (rows > 1 && values[0] - previous_time < rules.min_time_step_s)
      fail("column time_s: rows must be at least " + format_number(rules.min_time_step_s) + " s apart (" +
           cut(cells[0]) + " follows " + format_number(previous_time) + ")");
    previous_time = values[0];
    on_row(line_number, values, fail);
  }
  if (in.bad()) throw InputError(path + ": read error");
  if (columns.empty()) throw InputError(path + ": no header line: the file is empty");
}

// The header check of a file whose columns are given: exactly their names.
auto exactly(const std::vector<CsvColumn>& columns) {
  return [&columns](const std::vector<std::string_view>& cells, auto&& fail) {
    bool same = cells.size() == columns.size();
    for (std::size_t c = 0; same && c < columns.size(); ++c) same = cells[c] == columns[c].name;
    if (!same) fail("the header must be exactly \"" + column_names(columns) + "\"");
    return columns;
  };
}

}  // namespace

TimeSeriesCsv read_time_series_csv(const std::string& path, const std::vector<CsvColumn>& columns,
                                   double min_time_step_s) {
  TimeSeriesCsv table;
  CsvRules rules;
  rules.min_time_step_s = min_time_step_s;
  parse_time_series(path, rules, exactly(columns), [&](long, const std::vector<double>& values, auto&&) {
    table.time_s.push_back(values[0]);
    table.rows.emplace_back(values.begin() + 1, values.end());
  });
  return table;
}

TimeSeriesCsv read_time_series_csv(const std::string& path, const std::vector<std::string>& names) {
  std::vector<CsvColumn> columns;
  for (std::size_t c = 0; c < names.size(); ++c)
    columns.push_back({names[c], c == 0 ? Range::closed(0.0, 1e6) : Range::closed(-1e4, 1e4), ""});
  return read_time_series_csv(path, columns, kMinPathTimeStep);
}

RotorCommandSchedule load_rotor_commands_csv(const std::string& path, const RotorCommandLimits& limits) {
  if (!(limits.control_rate_hz > 0.0) || !std::isfinite(limits.control_rate_hz))
    throw std::logic_error("load_rotor_commands_csv: the control rate must be positive");
  std::vector<CsvColumn> columns = {{kCommandColumns[0], Range::closed(0.0, FlightTiming::kDuration.hi),
                                     "(a row after the longest flight never takes effect)"}};
  const std::string note = "(the rotor speed limits speed_min_radps, speed_max_radps of " +
                           (limits.airframe_file.empty() ? std::string("the airframe") : limits.airframe_file) + ")";
  for (std::size_t c = 1; c < kCommandColumns.size(); ++c)
    columns.push_back({kCommandColumns[c], Range::closed(limits.speed_min_radps, limits.speed_max_radps),
                       std::isfinite(limits.speed_max_radps) ? note : ""});
  RotorCommandSchedule schedule;
  long previous_line = 0, previous_tick = -1;
  parse_time_series(path, CsvRules{}, exactly(columns), [&](long line, const std::vector<double>& v, auto&& fail) {
    // The row → tick mapping of docs/formats.md §10.2: the nearest tick, if the time is on the grid.
    const double ticks = v[0] * limits.control_rate_hz;
    if (!on_control_grid(v[0], limits.control_rate_hz))
      fail("column time_s: " + format_number(v[0]) + " s is " + format_number(ticks - std::floor(ticks)) +
           " of a control period after tick " + format_number(std::floor(ticks)) + " at " +
           format_number(limits.control_rate_hz) + " Hz: each row's time must be a whole number of periods k / rate (within " +
           format_number(kTickTolerance) + " of a period); resample the file or choose --rate");
    const long tick = first_tick(v[0], limits.control_rate_hz);
    if (tick == previous_tick)
      fail("column time_s: " + format_number(v[0]) + " s falls on control tick " + std::to_string(tick) +
           " as line " + std::to_string(previous_line) + " does: one row per tick at " +
           format_number(limits.control_rate_hz) + " Hz");
    previous_line = line;
    previous_tick = tick;
    schedule.time_s.push_back(v[0]);
    schedule.speed_radps.emplace_back(v[1], v[2], v[3], v[4]);
  });
  if (schedule.time_s.empty()) throw InputError(path + ": no command rows after the header");
  return schedule;
}

void read_named_csv(const std::string& path, const std::function<void(const std::vector<std::string>&)>& on_header,
                    const std::function<void(const std::vector<double>&)>& on_row) {
  CsvRules rules;
  rules.max_rows = std::numeric_limits<long>::max();  // as long as the flight; nothing is kept here
  rules.non_finite = true;
  const auto named = [&](const std::vector<std::string_view>& cells, auto&& fail) {
    std::vector<CsvColumn> columns;
    std::vector<std::string> names;
    for (std::string_view cell : cells) {
      const std::string name(cell);
      if (name.empty()) fail("the header has an empty column name");
      if (std::find(names.begin(), names.end(), name) != names.end()) fail("the header repeats the column " + name);
      names.push_back(name);
      columns.push_back({name, Range::any(), ""});
    }
    if (names[0] != "time_s") fail("the header's first column must be time_s");
    on_header(names);
    return columns;
  };
  long rows = 0;
  parse_time_series(path, rules, named, [&](long, const std::vector<double>& values, auto&&) {
    ++rows;
    on_row(values);
  });
  if (rows == 0) throw InputError(path + ": no data rows after the header");
}

// ---- Writing ---------------------------------------------------------------------------------

NumberFormat parse_number_format(const std::string& text) {
  if (text == "10") return NumberFormat::ten_digits;
  if (text == "full") return NumberFormat::full;
  throw std::invalid_argument("the number format is \"10\" or \"full\"");
}

namespace {

// The longest number either format writes ("-2.2250738585072014e-308") and the room write_number
// is given.
constexpr std::size_t kNumberChars = 24;
constexpr std::size_t kNumberRoom = 32;

// x as append_number writes it, at p (kNumberRoom bytes of room), returning the end. std::to_chars
// with a precision is printf's %.10g (the same bytes, "nan", "-nan", "inf" and "-inf" included);
// without one, the shortest text that reads back to x.
char* write_number(char* p, double x, NumberFormat format) {
  if (x == 0.0) {  // "0" in both formats, never "-0"
    *p = '0';
    return p + 1;
  }
  const std::to_chars_result r = format == NumberFormat::ten_digits
                                     ? std::to_chars(p, p + kNumberRoom, x, std::chars_format::general, 10)
                                     : std::to_chars(p, p + kNumberRoom, x);
  return r.ptr;
}

}  // namespace

void append_number(std::string& out, double x, NumberFormat format) {
  char buf[kNumberRoom];
  out.append(buf, write_number(buf, x, format));
}

std::string format_number(double x) {
  std::string out;
  append_number(out, x);
  return out;
}

std::string csv_line(const std::vector<double>& row) {
  std::string out;
  for (std::size_t i = 0; i < row.size(); ++i) {
    if (i) out += ',';
    append_number(out, row[i]);
  }
  out += '\n';
  return out;
}

std::string csv_header(const std::vector<std::string>& columns) {
  std::string out;
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (i) out += ',';
    out += columns[i];
  }
  out += '\n';
  return out;
}

std::string csv_text(const std::vector<std::string>& columns, const std::vector<std::vector<double>>& rows) {
  CsvWriter w;
  w.header(columns);
  for (const std::vector<double>& row : rows) w.row(row);
  return w.text();
}

namespace {
// A file's text goes out in pieces of this size. Small enough to stay in the cache and to cost few
// first-touch page faults (about 10 us each on this project's VM: a 1 MB buffer's 256 took 3 ms of
// a `simulate`), large enough that the writes' system calls cost little.
constexpr std::size_t kFlushBytes = 1 << 16;
}

CsvWriter::CsvWriter(NumberFormat format) : format_(format) {}

CsvWriter::CsvWriter(const std::string& path, NumberFormat format)
    : format_(format), path_(path), tmp_(path + ".tmp." + std::to_string(::getpid())) {
  file_ = std::fopen(tmp_.c_str(), "wb");
  if (!file_) throw std::runtime_error("cannot write " + tmp_);
  buffer_.reserve(kFlushBytes + 4096);
}

CsvWriter::~CsvWriter() {
  if (file_) {
    std::fclose(file_);
    std::remove(tmp_.c_str());
  }
}

void CsvWriter::flush() {
  if (!file_ || size_ == 0) return;
  if (std::fwrite(buffer_.data(), 1, size_, file_) != size_) throw std::runtime_error("cannot write " + tmp_);
  size_ = 0;
}

void CsvWriter::header(const std::vector<std::string>& columns) {
  buffer_.resize(size_);
  buffer_ += csv_header(columns);
  size_ = buffer_.size();
}

void CsvWriter::row(const double* values, std::size_t n) {
  // The numbers are written in place past the text: number i starts within i (kNumberChars + 1)
  // bytes of the row's start and uses at most kNumberRoom bytes. The buffer keeps that room between
  // rows (text() cuts it), so it is zero-filled once per growth, not once per row.
  const std::size_t room = n * (kNumberChars + 1) + kNumberRoom + 1;
  if (buffer_.size() < size_ + room) buffer_.resize(std::max(size_ + room, buffer_.capacity()));
  char* const first = buffer_.data();
  char* p = first + size_;
  for (std::size_t i = 0; i < n; ++i) {
    p = write_number(p, values[i], format_);
    *p++ = ',';
  }
  if (n > 0) --p;  // the last comma
  *p++ = '\n';
  size_ = static_cast<std::size_t>(p - first);
  if (file_ && size_ >= kFlushBytes) flush();
}

void CsvWriter::commit() {
  if (!file_) throw std::logic_error("CsvWriter::commit: not writing a file");
  flush();
  const bool closed = std::fclose(file_) == 0;
  file_ = nullptr;
  if (!closed) {
    std::remove(tmp_.c_str());
    throw std::runtime_error("cannot write " + tmp_);
  }
  std::error_code ec;
  std::filesystem::rename(tmp_, path_, ec);
  if (ec) {
    std::remove(tmp_.c_str());
    throw std::runtime_error("cannot rename " + tmp_ + " to " + path_ + ": " + ec.message());
  }
}

// ---- Open-loop traces ------------------------------------------------------------------------

std::vector<std::string> state_trace_columns() {
  return {"x_m",       "y_m",       "z_m",       "vx_mps",    "vy_mps",    "vz_mps",    "qw",
          "qx",        "qy",        "qz",        "roll_rad",  "pitch_rad", "yaw_rad",   "p_radps",
          "q_radps",   "r_radps",   "omega1_radps", "omega2_radps", "omega3_radps", "omega4_radps"};
}

double* write_state_columns(const PlantState<double>& x, double* out) {
  for (int i = 0; i < 10; ++i) *out++ = x(i);
  const Eigen::Vector3d euler = euler_zyx<double>(rotation_WB<double>(quaternion_WB(x)));
  for (int i = 0; i < 3; ++i) *out++ = euler(i);
  for (int i = 10; i < kStateSize; ++i) *out++ = x(i);
  return out;
}

void append_state_columns(const PlantState<double>& x, std::vector<double>& row) {
  const std::size_t at = row.size();
  row.resize(at + kStateSize + 3);  // the state and its three Euler angles
  write_state_columns(x, row.data() + at);
}

std::vector<std::string> open_loop_trace_columns() {
  std::vector<std::string> columns = {"time_s"};
  for (const auto& c : state_trace_columns()) columns.push_back(c);
  for (int i = 1; i <= 4; ++i) columns.push_back("cmd" + std::to_string(i) + "_radps");
  return columns;
}

void open_loop_trace_row(double t, const PlantState<double>& x, const Eigen::Vector4d& cmd, std::vector<double>& row) {
  row.clear();
  row.push_back(t);
  append_state_columns(x, row);
  for (int i = 0; i < 4; ++i) row.push_back(cmd(i));
}

std::string open_loop_trace_csv(const OpenLoopTrace& trace) {
  CsvWriter w;
  w.header(open_loop_trace_columns());
  std::vector<double> row;
  for (std::size_t k = 0; k < trace.time_s.size(); ++k) {
    open_loop_trace_row(trace.time_s[k], trace.state[k], trace.command_radps[k], row);
    w.row(row);
  }
  return w.text();
}

}  // namespace quadtune
