#pragma once
// problems/airframes/*.json: the format is documented in README.md ("Airframe files") and in
// schemas/airframe.schema.json. Loading is strict (io/strict_json.hpp).
#include <nlohmann/json.hpp>
#include <string>

#include "quadtune/plant/airframe.hpp"

namespace quadtune {

inline constexpr int kAirframeFormatVersion = 1;

Airframe load_airframe(const std::string& path);
// Reads an airframe from an already parsed JSON object; `file` and `pointer` name it in errors.
Airframe read_airframe(const nlohmann::json& json, const std::string& file, const std::string& pointer = "");

}  // namespace quadtune
