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
#include "quadtune/sim/monte_carlo.hpp"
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

inline constexpr double kNormalSearchStds = 4.0;

// Held-out draws (docs/formats.md §4.2): more samples of a set's generators, never one of the
// set's own scenarios (its indices 0 .. size() - 1, what `validate --set` flies). Draw i of pool p
// is sample j = p kPoolStride + i / G of generator i mod G (G the set's generators, in order):
// beyond every generator's count (at most kMaxGeneratorCount), and disjoint between pools.
enum class DrawPool { training = 1, check = 2 };  // check: the robust rounds' (workflow/robust.hpp)
inline constexpr int kPoolStride = 1 << 24;
inline constexpr int kMaxPoolDraws = kPoolStride;  // draws i in [0, kMaxPoolDraws) per pool

struct ReplaySet {
  nlohmann::json set;
  int index = 0;
};

struct DisturbanceSet final : ScenarioSource {
  std::string file;
  std::string sha256;
  std::string name;
  std::string description;
  std::vector<DisturbanceSetEntry> entries;

  int size() const override;
  // Scenario k, 0 <= k < size() (else std::out_of_range).
  DrawnScenario draw(int k) const override;

  // The worst-case search (quadtune validate --worst-case): the continuous parameters of scenario
  // k's generator with their box (uniform and truncated normal: [low, high]; normal: mean +-
  // kNormalSearchStds std) and the values drawn for k; empty for a fixed scenario.
  std::vector<SearchableParameter> search_box(int k) const override;
  // Scenario k with `values` (one per search_box(k) entry) in place of the drawn ones; every other
  // draw, the scenario seed included, is scenario k's. InputError if a value breaks a scenario rule.
  DrawnScenario draw_with(int k, const std::vector<double>& values) const override;
  // Draw i of a held-out pool (above). std::invalid_argument when the set has no generator.
  DrawnScenario draw_held_out(DrawPool pool, int i) const;
  int generator_count() const;
  // A disturbance set of one generator whose scenario `index` is that same flight, for
  // `simulate --set FILE --scenario index` to fly.
  ReplaySet replay_set_with(int k, const std::vector<double>& values, const std::string& description) const;

 private:
  std::pair<int, int> locate(int k) const;  // (entry, sample within it)
  DrawnScenario draw_sample(int k, const std::vector<double>* values) const;
};

// Strict loading (core/strict_json.hpp): every sample of every generator is drawn and read once,
// so a distribution that can leave a value's rule is refused here, naming the file and the path.
// The format of a disturbance-set file: the loader's rules, and its schema
// (`quadtune schema --format disturbance_set`).
const ObjectFormat& disturbance_set_format();

DisturbanceSet load_disturbance_set(const std::string& path);

}  // namespace quadtune
