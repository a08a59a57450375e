#include "quadtune/io/disturbance_set.hpp"

#include <set>
#include <stdexcept>

#include "quadtune/core/strict_json.hpp"
#include "quadtune/io/scenario_json.hpp"
#include "quadtune/io/sha256.hpp"

namespace quadtune {

namespace {

Distribution read_distribution(JsonReader r, std::vector<nlohmann::json>& choices) {
  Distribution d;
  switch (r.choice("type", {"fixed", "uniform", "normal", "truncated_normal", "choice"})) {
    case 0:
      d.kind = DistributionKind::fixed;
      d.value = r.number("value", Range::any());
      break;
    case 1:
      d.kind = DistributionKind::uniform;
      d.low = r.number("low", Range::any());
      d.high = r.number("high", Range::any());
      if (d.high < d.low) r.fail("high", "must be >= low (" + describe_value(d.low) + ")");
      break;
    case 2:
      d.kind = DistributionKind::normal;
      d.mean = r.number("mean", Range::any());
      d.std = r.number("std", Range::positive());
      break;
    case 3:
      d.kind = DistributionKind::truncated_normal;
      d.mean = r.number("mean", Range::any());
      d.std = r.number("std", Range::positive());
      d.low = r.number("low", Range::any());
      d.high = r.number("high", Range::any());
      if (d.high <= d.low) r.fail("high", "must be > low (" + describe_value(d.low) + ")");
      if (!(d.truncation_mass() >= 1e-3))
        r.fail("low", "[low, high] must hold at least 1e-3 of the normal's probability (it holds " +
                          describe_value(d.truncation_mass()) + ")");
      break;
    default: {
      d.kind = DistributionKind::choice;
      const nlohmann::json& values = r.raw("values");
      if (!values.is_array() || values.empty()) r.fail("values", "must be a non-empty array");
      for (const auto& v : values) choices.push_back(v);
      d.choice_count = choices.size();
      break;
    }
  }
  r.finish();
  return d;
}

struct SampleSpec {
  ScenarioSpec spec;  // seed = the generator's seed (realise_sample derives the sample's)
  nlohmann::json drawn = nlohmann::json::object();
};

// The parameters a worst-case search moves: every one with a continuous distribution.
bool searchable(const Distribution& d) {
  return d.kind == DistributionKind::uniform || d.kind == DistributionKind::truncated_normal ||
         d.kind == DistributionKind::normal;
}

// Sample j of a generator (disturbance_set.hpp: counter-based seeding). `values`, if given, replace
// the drawn values of the searchable parameters, in order (the draws still happen, so the other
// parameters and the scenario seed are those of sample j).
SampleSpec sample_spec(const std::string& file, const DisturbanceSetEntry& e, int j,
                       const std::vector<double>* values = nullptr) {
  SampleSpec s;
  const std::uint64_t scenario_seed = splitmix64(e.seed + static_cast<std::uint64_t>(j));
  ScenarioRng rng(splitmix64(scenario_seed));
  nlohmann::json t = e.template_json;
  std::size_t next_value = 0;
  for (const DisturbanceParameter& p : e.parameters) {
    double x = p.distribution.sample(rng);
    if (values && searchable(p.distribution)) x = values->at(next_value++);
    const nlohmann::json v =
        p.distribution.kind == DistributionKind::choice ? p.choices[static_cast<std::size_t>(x)] : nlohmann::json(x);
    t[nlohmann::json::json_pointer(p.path)] = v;
    s.drawn[p.path] = v;
  }
  t["seed"] = 0;
  try {
    JsonReader r(t, file, e.pointer + "/template");
    s.spec = read_scenario_spec(r);
  } catch (const InputError& err) {
    throw InputError(std::string(err.what()) + " (in sample " + std::to_string(j) + " of the generator " + e.pointer +
                     ", which drew " + s.drawn.dump() + ": narrow its distributions)");
  }
  s.spec.seed = e.seed;
  return s;
}

DisturbanceSetEntry read_generator(JsonReader& r, const std::string& pointer) {
  DisturbanceSetEntry e;
  e.pointer = pointer;
  e.generator = true;
  if (r.has("seed") && r.raw("seed").is_number_unsigned() && r.raw("seed").get<std::uint64_t>() > 1ULL << 53)
    r.fail("seed", "value " + r.raw("seed").dump() + " is out of range: must be an integer in [0, 2^53]");
  e.seed = static_cast<std::uint64_t>(r.integer("seed", 0, kMaxScenarioSeed));
  e.count = static_cast<int>(r.integer("count", 1, kMaxGeneratorCount));
  e.template_json = r.raw("template");
  if (!e.template_json.is_object()) r.fail("template", "must be a JSON object (a scenario without its seed)");
  if (e.template_json.contains("seed"))
    r.fail_at(r.pointer("template") + "/seed", "not allowed: a generator's samples are seeded from its own seed");
  {
    // The template itself must be a valid scenario.
    nlohmann::json t = e.template_json;
    t["seed"] = 0;
    JsonReader tr(t, r.file(), r.pointer("template"));
    read_scenario_spec(tr);
  }
  std::set<std::string> paths;
  int i = 0;
  for (JsonReader p : r.objects("parameters")) {
    DisturbanceParameter param;
    param.path = p.string("path");
    const std::string where = r.pointer("parameters") + "/" + std::to_string(i) + "/path";
    nlohmann::json::json_pointer ptr;
    try {
      ptr = nlohmann::json::json_pointer(param.path);
    } catch (const nlohmann::json::exception&) {
      r.fail_at(where, "\"" + param.path + "\" is not a JSON pointer (RFC 6901, e.g. \"/mass_error\")");
    }
    if (param.path.empty() || !e.template_json.contains(ptr))
      r.fail_at(where, "\"" + param.path + "\" names no value of the template");
    if (param.path == "/name") r.fail_at(where, "the name cannot be drawn");
    if (!paths.insert(param.path).second) r.fail_at(where, "\"" + param.path + "\" is drawn twice");
    param.distribution = read_distribution(p.object("distribution"), param.choices);
    if (param.distribution.kind != DistributionKind::choice && !e.template_json.at(ptr).is_number())
      r.fail_at(where, "\"" + param.path + "\" is not a number in the template; only choice can draw it");
    p.finish();
    e.parameters.push_back(std::move(param));
    ++i;
  }
  return e;
}

}  // namespace

int DisturbanceSet::size() const {
  int n = 0;
  for (const auto& e : entries) n += e.size();
  return n;
}

std::pair<int, int> DisturbanceSet::locate(int k) const {
  if (k < 0 || k >= size())
    throw std::out_of_range("scenario " + std::to_string(k) + " of " + file + ": the set has scenarios 0.." +
                            std::to_string(size() - 1));
  int first = 0;
  for (std::size_t i = 0; i < entries.size(); ++i) {
    if (k < first + entries[i].size()) return {static_cast<int>(i), k - first};
    first += entries[i].size();
  }
  throw std::logic_error("DisturbanceSet::locate: unreachable");
}

DrawnScenario DisturbanceSet::draw(int k) const { return draw_sample(k, nullptr); }

DrawnScenario DisturbanceSet::draw_sample(int k, const std::vector<double>* values) const {
  const auto [i, j] = locate(k);
  const DisturbanceSetEntry& e = entries[static_cast<std::size_t>(i)];
  DrawnScenario d;
  d.record = {{"set", name}, {"file", file}, {"sha256", sha256}, {"index", k}, {"entry", i}};
  if (!e.generator) {
    d.scenario = Scenario::realise(e.scenario);
    d.record["sample"] = nullptr;
    d.record["parameters"] = nlohmann::json::object();
  } else {
    SampleSpec s = sample_spec(file, e, j, values);
    d.scenario = Scenario::realise_sample(s.spec, j);
    d.record["sample"] = j;
    d.record["parameters"] = s.drawn;
  }
  return d;
}

std::vector<SearchableParameter> DisturbanceSet::search_box(int k) const {
  const auto [i, j] = locate(k);
  const DisturbanceSetEntry& e = entries[static_cast<std::size_t>(i)];
  std::vector<SearchableParameter> box;
  if (!e.generator) return box;
  const nlohmann::json drawn = sample_spec(file, e, j).drawn;
  for (const DisturbanceParameter& p : e.parameters) {
    const Distribution& d = p.distribution;
    if (!searchable(d)) continue;
    SearchableParameter b{p.path, d.low, d.high, drawn.at(p.path).get<double>()};
    if (d.kind == DistributionKind::normal) {
      b.low = d.mean - kNormalSearchStds * d.std;
      b.high = d.mean + kNormalSearchStds * d.std;
    }
    box.push_back(b);
  }
  return box;
}

DrawnScenario DisturbanceSet::draw_with(int k, const std::vector<double>& values) const {
  if (values.size() != search_box(k).size())
    throw std::invalid_argument("DisturbanceSet::draw_with: one value per searchable parameter");
  return draw_sample(k, &values);
}

ReplaySet DisturbanceSet::replay_set_with(int k, const std::vector<double>& values, const std::string& description) const {
  const auto [i, j] = locate(k);
  const DisturbanceSetEntry& e = entries[static_cast<std::size_t>(i)];
  if (!e.generator) throw std::invalid_argument("DisturbanceSet::replay_set_with: scenario " + std::to_string(k) + " is fixed");
  nlohmann::json t = e.template_json;
  const SampleSpec sample = sample_spec(file, e, j, &values);
  for (const auto& [path, value] : sample.drawn.items()) t[nlohmann::json::json_pointer(path)] = value;
  // The generator's own seed and sample j: scenario j of this set is realised exactly as scenario k
  // of this one (a fixed scenario could not carry the 64-bit seed splitmix64(seed + j)).
  nlohmann::json entry = {{"type", "monte_carlo"}, {"seed", e.seed}, {"count", j + 1}, {"template", t},
                          {"parameters", nlohmann::json::array()}};
  nlohmann::json set = {{"format", "quadtune.disturbance_set"}, {"version", kDisturbanceSetFormatVersion},
                        {"name", name + "_worst_case"}, {"description", description},
                        {"entries", nlohmann::json::array({entry})}};
  return {set, j};
}

DisturbanceSet load_disturbance_set(const std::string& path) {
  DisturbanceSet set;
  set.file = path;
  const std::string bytes = read_file_bytes(path);
  set.sha256 = sha256_hex(bytes);
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(bytes);
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(path + ": not valid JSON: " + e.what());
  }
  if (!json.is_object()) throw InputError(path + ": must be a JSON object");
  JsonReader r(json, path);
  if (r.string("format") != "quadtune.disturbance_set") r.fail("format", "must be \"quadtune.disturbance_set\"");
  r.integer("version", kDisturbanceSetFormatVersion, kDisturbanceSetFormatVersion);
  set.name = r.string("name");
  if (set.name.empty()) r.fail("name", "must not be empty");
  set.description = r.string("description");
  const std::vector<JsonReader> entries = r.objects("entries");
  if (entries.empty()) r.fail("entries", "must not be empty");
  long total = 0;
  for (std::size_t i = 0; i < entries.size(); ++i) {
    JsonReader e = entries[i];
    const std::string pointer = r.pointer("entries") + "/" + std::to_string(i);
    DisturbanceSetEntry entry;
    if (e.choice("type", {"scenario", "monte_carlo"}) == 0) {
      entry.pointer = pointer;
      JsonReader s = e.object("scenario");
      entry.scenario = read_scenario_spec(s);
    } else {
      entry = read_generator(e, pointer);
    }
    e.finish();
    total += entry.size();
    if (total > 1000000) r.fail("entries", "must hold at most 1e6 scenarios in all");
    set.entries.push_back(std::move(entry));
  }
  r.finish();
  // Draw and read every sample once: a drawn value outside its rule is refused now, not mid-run.
  for (const DisturbanceSetEntry& e : set.entries)
    if (e.generator)
      for (int j = 0; j < e.count; ++j) sample_spec(path, e, j);
  return set;
}

}  // namespace quadtune
