#pragma once
// The "reference" object of a problem file (strict, core/strict_json.hpp; its format table is
// reference_format(mode)). The flight mode comes
// from the caller, not from this object. Two forms:
//   {"channels": {NAME: SIGNAL, ...}}    exactly the four reference_channel_names(mode)
//   {"path": PATH, "yaw": SIGNAL}        position mode only
// SIGNAL  {"type": "hold", "value": v}
//         {"type": "step", "from": a, "to": b, "start_s": t0, "rise_time_s": T}
//         {"type": "sines", "offset": c, "terms": [{"amplitude": A, "frequency_radps": w, "phase_rad": p}, ...]}
// PATH    {"type": "circle", "center_m": [x, y, z], "radius_m": r, "angular_rate_radps": w, "phase_rad": p}
//         {"type": "figure_eight", "center_m": [x, y, z], "size_m": a, "angular_rate_radps": w}
//         {"type": "waypoints", "points": [{"time_s": t, "position_m": [x, y, z]}, ...],
//          "segments": "rest_to_rest" (default) | "minimum_snap"}
//         {"type": "csv", "file": "trajectory.csv",   (relative to the JSON file's directory)
//          "interpolation": "cubic" (default) | "quintic"}
// The equations are in sim/reference.hpp.
#include <memory>
#include <string>

#include "quadtune/core/json_format.hpp"
#include "quadtune/core/strict_json.hpp"
#include "quadtune/runtime/flight_mode.hpp"
#include "quadtune/sim/reference.hpp"

namespace quadtune {

// The format of a reference object in `mode` (core/json_format.hpp).
FormatPtr reference_format(FlightMode mode);

// `reader` is the reference object itself (bound to the format or not); every reader here calls
// finish() on what it reads.
std::unique_ptr<Reference> read_reference(JsonReader& reader, FlightMode mode);
Signal read_signal(JsonReader& reader);
Path read_path(JsonReader& reader);

// A sampled trajectory: header "time_s,x_m,y_m,z_m", '#' comment lines, times from 0 strictly
// increasing, at least 2 rows, finite numbers; any violation is an InputError naming file and line.
SplinePath load_path_csv(const std::string& path);
QuinticSplinePath load_path_csv_quintic(const std::string& path);  // the same file, a quintic spline

}  // namespace quadtune
