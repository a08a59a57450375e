#pragma once
// CSV files: the rotor-command schedules users replay, and the state traces quadtune writes.
// Numbers are written with %.10g: the same run gives the same bytes.
#include <limits>
#include <string>
#include <vector>

#include "quadtune/sim/open_loop.hpp"

namespace quadtune {

// Header: time_s,omega1_radps,omega2_radps,omega3_radps,omega4_radps (rotor numbering of
// runtime/rotor_layout.hpp). Lines starting with '#' are comments. Times start at 0 and increase
// strictly; speeds are finite and >= 0. Any violation is an InputError naming file, line and column.
RotorCommandSchedule load_rotor_commands_csv(const std::string& path);

// A time series: header exactly `columns` (the first is time_s), '#' comment lines, finite
// numbers, the other columns >= min_value, times from 0 strictly increasing. The rules of every
// CSV input (rotor commands, reference paths); errors name file, line and column.
struct TimeSeriesCsv {
  std::vector<double> time_s;
  std::vector<std::vector<double>> rows;  // the columns after time_s
};
TimeSeriesCsv read_time_series_csv(const std::string& path, const std::vector<std::string>& columns,
                                   double min_value = -std::numeric_limits<double>::infinity());

// The state trace of an open-loop flight (columns in README.md, "Trace CSV").
std::string open_loop_trace_csv(const OpenLoopTrace& trace);

// Column names and values of one state, in trace order.
std::vector<std::string> state_trace_columns();
void append_state_columns(const PlantState<double>& x, std::vector<double>& row);

std::string format_number(double x);
std::string csv_line(const std::vector<double>& row);
std::string csv_header(const std::vector<std::string>& columns);
// A header and its rows, each row as wide as the header.
std::string csv_text(const std::vector<std::string>& columns, const std::vector<std::vector<double>>& rows);

}  // namespace quadtune
