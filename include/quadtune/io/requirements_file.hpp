#pragma once
// Validation requirements (docs/formats.md §6): the "requirements" array of a problem's
// validation section, or a `quadtune.requirements` file for `quadtune validate --requirements`:
//   {"format": "quadtune.requirements", "version": 1, "name": "...", "description": "...",
//    "requirements": [{"metric": "rms_error.z", "percentile": 95, "max": 0.05},
//                     {"metric": "crashed_scenarios", "max": 0}, ...]}
// metric: one of scenario_metric_names(mode) (sim/requirements.hpp) or "crashed_scenarios";
// percentile in (0, 100] (not given for crashed_scenarios); max >= 0 (an integer for
// crashed_scenarios). At least one requirement; the same metric at the same percentile twice is an
// error.
#include <string>
#include <vector>

#include "quadtune/core/json_format.hpp"
#include "quadtune/core/strict_json.hpp"
#include "quadtune/sim/requirements.hpp"

namespace quadtune {

inline constexpr int kRequirementsFormatVersion = 1;

struct RequirementsFile {
  std::string file;
  std::string sha256;
  std::string name;
  std::string description;
  std::vector<Requirement> requirements;
};

// The format of one requirement (core/json_format.hpp), and of a requirements file:
// `quadtune schema --format requirements`.
FormatPtr requirement_format();
const ObjectFormat& requirements_file_format();

// The array under `key` of `reader`, whose format's field `key` is objects of requirement_format().
std::vector<Requirement> read_requirements(JsonReader& reader, const std::string& key, FlightMode mode);

RequirementsFile load_requirements_file(const std::string& path, FlightMode mode);

}  // namespace quadtune
