#pragma once
// The "tuning" section of a problem file (docs/formats.md): the search space, the cost, the
// training scenarios and the optimizer pipeline, read strictly (errors name the file and the
// JSON path).
#include <string>

#include "quadtune/core/json_format.hpp"
#include "quadtune/core/strict_json.hpp"
#include "quadtune/tune/tuning_spec.hpp"

namespace quadtune {

// The formats of the tuning section and of one optimizer stage (core/json_format.hpp).
const FormatPtr& tuning_format();
const FormatPtr& stage_format();

// `reader` is the tuning object itself (bound to tuning_format() or not); calls finish() on it. `start` is the problem's starting
// gain set: the search space names its gains and must contain its values.
TuningSpec read_tuning_spec(JsonReader& reader, const GainSet& start);

// One optimizer stage object; calls finish() on it.
StageSpec read_stage(JsonReader& reader);

// Reads the "search_space" array (under `key` of a reader bound to tuning_format()) for the given starting gain set; every entry names a gain of the
// gain set's controller type, its channels, bounds within the gain's own range, and its scale. The
// starting gain set must lie inside the bounds.
SearchSpace read_search_space(JsonReader& reader, const std::string& key, const GainSet& start);

}  // namespace quadtune
