#pragma once
// The files a closed-loop flight leaves: its metrics as JSON and its per-tick trace as CSV
// (README.md, "Closed-loop trace CSV").
#include <nlohmann/json.hpp>
#include <string>

#include "quadtune/sim/flight_record.hpp"

namespace quadtune {

nlohmann::ordered_json metrics_to_json(const FlightMetrics& metrics);

std::string flight_trace_csv(const FlightRecord& record, ControllerType type);

}  // namespace quadtune
