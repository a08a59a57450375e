#pragma once
// Disturbance sets, `quadtune.disturbance_set` v1 (problems/disturbances/*.json; docs/formats.md §4,
// schemas/disturbance_set.schema.json, generated from disturbance_set_format()): a list of entries, each a fixed scenario or a Monte Carlo
// generator (a scenario template, a count, a seed, and per parameter a distribution over the value
// at a JSON pointer inside the template). The entries are numbered in order into one index
// k = 0 .. size() - 1 (a scenario counts 1, a generator its count).
//
// Counter-based seeding: sample j of a generator with seed s is realised with the scenario seed
// splitmix64(s + j) (Scenario::realise_sample), and its parameters are drawn, in the listed order,
// from ScenarioRng(splitmix64(splitmix64(s + j))). Scenario k is therefore a function of the set
// and k alone: any one can be flown alone, on any thread count, in any order.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "quadtune/core/json_format.hpp"
#include "quadtune/sim/distribution.hpp"
#include "quadtune/sim/scenario.hpp"

namespace quadtune {

inline constexpr int kDisturbanceSetFormatVersion = 1;
inline constexpr int kMaxGeneratorCount = 10000;

struct DisturbanceParameter {
  std::string path;  // JSON pointer into the template, e.g. "/disturbances/0/bound/0"
  Distribution distribution;
  std::vector<nlohmann::json> choices;  // choice: the values, drawn by index
};

struct DisturbanceSetEntry {
  std::string pointer;   // "/entries/<i>" in the file, for messages
  bool generator = false;
  ScenarioSpec scenario;  // a fixed scenario
  // A generator:
  nlohmann::json template_json;
  std::uint64_t seed = 0;
  int count = 0;
  std::vector<DisturbanceParameter> parameters;

  int size() const { return generator ? count : 1; }
};

// Scenario k of a set and what was drawn for it (for metrics and replay).
struct DrawnScenario {
  Scenario scenario;
  // {"set": name, "file": path, "sha256": hex, "index": k, "entry": i, "sample": j or null,
  //  "parameters": {pointer: drawn value, ...}}
  nlohmann::json record;
};

struct DisturbanceSet {
  std::string file;
  std::string sha256;
  std::string name;
  std::string description;
  std::vector<DisturbanceSetEntry> entries;

  int size() const;
  // Scenario k, 0 <= k < size() (else std::out_of_range).
  DrawnScenario draw(int k) const;
};

// Strict loading (core/strict_json.hpp): every sample of every generator is drawn and read once,
// so a distribution that can leave a value's rule is refused here, naming the file and the path.
// The format of a disturbance-set file: the loader's rules, and its schema
// (`quadtune schema --format disturbance_set`).
const ObjectFormat& disturbance_set_format();

DisturbanceSet load_disturbance_set(const std::string& path);

}  // namespace quadtune
