#pragma once
// The runtime's configuration from a header written by `quadtune export --format cpp-header`
// (docs/formats.md §8). The header is self-contained (the standard library only): a constexpr
// aggregate of the whole gain set, and for_each_field(config, f), which calls f(pointer, value)
// with the JSON pointer of every field of the gain-set format. Its to_runtime<quadtune::GainSet>()
// calls the function below (found by argument-dependent lookup once this header is included), which
// rebuilds the gain-set JSON from those fields and loads it with the strict loader: a header
// configures exactly the controller its JSON would, and breaks the same rules if edited by hand.
#include <cstddef>
#include <string>
#include <type_traits>

#include <nlohmann/json.hpp>

#include "quadtune/runtime/gain_set_file.hpp"

namespace quadtune {

template <typename VisitFields>
GainSet from_exported_fields(GainSet* /*tag*/, VisitFields visit_fields, const std::string& origin) {
  nlohmann::json json;
  visit_fields([&json](const char* pointer, const auto& value) {
    using V = std::decay_t<decltype(value)>;
    const nlohmann::json::json_pointer at(pointer);
    if constexpr (std::is_same_v<V, std::nullptr_t>) {
      json[at] = nullptr;
    } else if constexpr (std::is_same_v<V, const char*> || std::is_same_v<V, char*>) {
      json[at] = std::string(value);
    } else if constexpr (std::is_class_v<V> && std::is_empty_v<V>) {
      json[at] = nlohmann::json::object();  // an object without fields (se3's structure)
    } else if constexpr (std::is_same_v<V, bool>) {
      json[at] = value;
    } else if constexpr (std::is_integral_v<V>) {
      json[at] = static_cast<long long>(value);
    } else {
      json[at] = static_cast<double>(value);  // float widens exactly
    }
  });
  return read_gain_set(json, origin);
}

}  // namespace quadtune
