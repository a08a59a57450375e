#pragma once
// Gain-set files (`quadtune.gainset` version 1): one JSON file fully defines a controller. The
// format is documented in docs/formats.md and schemas/gainset.schema.json (generated from gain_set_format()).
// Part of the runtime library: nlohmann-json only.
#include <nlohmann/json.hpp>
#include <string>

#include "quadtune/core/json_format.hpp"
#include "quadtune/runtime/gains.hpp"

namespace quadtune {

inline constexpr int kGainSetFormatVersion = 1;

// The format of a gain-set file: the loader's rules, and its schema (`quadtune schema --format gainset`).
const ObjectFormat& gain_set_format();

GainSet load_gain_set(const std::string& path);
GainSet read_gain_set(const nlohmann::json& json, const std::string& file);
// Canonical JSON: fixed key order, numbers in shortest round-trip form; write, read and write
// again gives the same bytes.
nlohmann::ordered_json gain_set_to_json(const GainSet& set);
std::string gain_set_to_string(const GainSet& set);

// The first rule between gains that `set` breaks, as "<JSON pointer>: <message>", or empty. The
// loader rejects such files; the tuner gives such candidates the crash penalty.
std::string gain_rule_violation(const GainSet& set);

}  // namespace quadtune
