#pragma once
// problems/airframes/*.json: the format is documented in docs/formats.md §11 and in
// schemas/airframe.schema.json (generated from airframe_format()). Loading is strict (core/strict_json.hpp).
#include <nlohmann/json.hpp>
#include <string>

#include "quadtune/core/json_format.hpp"
#include "quadtune/plant/airframe.hpp"

namespace quadtune {

inline constexpr int kAirframeFormatVersion = 1;

// The format of an airframe file: the loader's rules, and its schema (`quadtune schema --format airframe`).
const ObjectFormat& airframe_format();

Airframe load_airframe(const std::string& path);
// Reads an airframe from an already parsed JSON object; `file` and `pointer` name it in errors.
Airframe read_airframe(const nlohmann::json& json, const std::string& file, const std::string& pointer = "");

}  // namespace quadtune
