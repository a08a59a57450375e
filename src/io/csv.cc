#include "quadtune/io/csv.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "quadtune/core/strict_json.hpp"

namespace quadtune {

namespace {
const std::vector<std::string> kCommandColumns = {"time_s", "omega1_radps", "omega2_radps", "omega3_radps",
                                                  "omega4_radps"};

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  std::istringstream s(line);
  while (std::getline(s, cell, ',')) {
    const auto b = cell.find_first_not_of(" \t\r");
    const auto e = cell.find_last_not_of(" \t\r");
    cells.push_back(b == std::string::npos ? "" : cell.substr(b, e - b + 1));
  }
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}
}  // namespace

std::string format_number(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", x == 0.0 ? 0.0 : x);  // no "-0"
  return buf;
}

std::string csv_line(const std::vector<double>& row) {
  std::string out;
  for (std::size_t i = 0; i < row.size(); ++i) {
    if (i) out += ',';
    out += format_number(row[i]);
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

TimeSeriesCsv read_time_series_csv(const std::string& path, const std::vector<std::string>& columns, double min_value) {
  require_regular_file(path);  // a directory or FIFO: a message, never a block
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open the file");
  TimeSeriesCsv table;
  std::string line;
  long line_number = 0;
  bool header_seen = false;
  auto fail = [&](const std::string& message) {
    throw InputError(path + ": line " + std::to_string(line_number) + ": " + message);
  };
  const std::size_t n = columns.size();
  while (std::getline(in, line)) {
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    const auto cells = split(line);
    if (!header_seen) {
      if (cells != columns) {
        std::string expected = csv_header(columns);
        expected.pop_back();
        fail("the header must be exactly \"" + expected + "\"");
      }
      header_seen = true;
      continue;
    }
    if (cells.size() != n) fail("expected " + std::to_string(n) + " columns, got " + std::to_string(cells.size()));
    std::vector<double> values(n);
    for (std::size_t c = 0; c < n; ++c) {
      char* end = nullptr;
      values[c] = std::strtod(cells[c].c_str(), &end);
      if (cells[c].empty() || end != cells[c].c_str() + cells[c].size() || !std::isfinite(values[c]))
        fail("column " + columns[c] + ": \"" + cells[c] + "\" is not a finite number");
      if (c > 0 && values[c] < min_value)
        fail("column " + columns[c] + ": value " + cells[c] + " must be >= " + format_number(min_value));
    }
    if (table.time_s.empty() && values[0] != 0.0) fail("column time_s: the first row must be at time 0");
    if (!table.time_s.empty() && values[0] <= table.time_s.back())
      fail("column time_s: times must increase strictly (" + cells[0] + " follows " + format_number(table.time_s.back()) +
           ")");
    table.time_s.push_back(values[0]);
    table.rows.emplace_back(values.begin() + 1, values.end());
  }
  if (!header_seen) throw InputError(path + ": no header line: the file is empty");
  return table;
}

RotorCommandSchedule load_rotor_commands_csv(const std::string& path) {
  const TimeSeriesCsv table = read_time_series_csv(path, kCommandColumns, 0.0);
  if (table.time_s.empty()) throw InputError(path + ": no command rows after the header");
  RotorCommandSchedule schedule;
  schedule.time_s = table.time_s;
  for (const auto& r : table.rows) schedule.speed_radps.emplace_back(r[0], r[1], r[2], r[3]);
  return schedule;
}

std::vector<std::string> state_trace_columns() {
  return {"x_m",       "y_m",       "z_m",       "vx_mps",    "vy_mps",    "vz_mps",    "qw",
          "qx",        "qy",        "qz",        "roll_rad",  "pitch_rad", "yaw_rad",   "p_radps",
          "q_radps",   "r_radps",   "omega1_radps", "omega2_radps", "omega3_radps", "omega4_radps"};
}

void append_state_columns(const PlantState<double>& x, std::vector<double>& row) {
  for (int i = 0; i < 10; ++i) row.push_back(x(i));
  const Eigen::Vector3d euler = euler_zyx<double>(rotation_WB<double>(quaternion_WB(x)));
  for (int i = 0; i < 3; ++i) row.push_back(euler(i));
  for (int i = 10; i < kStateSize; ++i) row.push_back(x(i));
}

std::string open_loop_trace_csv(const OpenLoopTrace& trace) {
  std::vector<std::string> columns = {"time_s"};
  for (const auto& c : state_trace_columns()) columns.push_back(c);
  for (int i = 1; i <= 4; ++i) columns.push_back("cmd" + std::to_string(i) + "_radps");
  std::string out = csv_header(columns);
  std::vector<double> row;
  for (std::size_t k = 0; k < trace.time_s.size(); ++k) {
    row.clear();
    row.push_back(trace.time_s[k]);
    append_state_columns(trace.state[k], row);
    for (int i = 0; i < 4; ++i) row.push_back(trace.command_radps[k](i));
    out += csv_line(row);
  }
  return out;
}

std::string csv_text(const std::vector<std::string>& columns, const std::vector<std::vector<double>>& rows) {
  std::string out = csv_header(columns);
  for (const std::vector<double>& row : rows) out += csv_line(row);
  return out;
}

}  // namespace quadtune
