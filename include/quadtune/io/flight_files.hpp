#pragma once
// The files a closed-loop flight leaves: its metrics as JSON and its per-tick trace as CSV
// (README.md, "Closed-loop trace CSV").
#include <nlohmann/json.hpp>
#include <string>

#include "quadtune/io/csv.hpp"
#include "quadtune/sim/flight_record.hpp"

namespace quadtune {

nlohmann::ordered_json metrics_to_json(const FlightMetrics& metrics);

// The trace as text (numbers as %.10g).
std::string flight_trace_csv(const FlightRecord& record, ControllerType type);
// The same rows streamed to `path` (whole or not at all, io/csv.hpp CsvWriter): memory the 1 MiB
// buffer only; with NumberFormat::ten_digits the bytes of flight_trace_csv.
void write_flight_trace_csv(const std::string& path, const FlightRecord& record, ControllerType type,
                            NumberFormat format = NumberFormat::ten_digits);

}  // namespace quadtune
