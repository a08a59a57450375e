#include "quadtune/io/disturbance_set.hpp"

#include <algorithm>
#include <set>
#include <stdexcept>

#include "quadtune/core/json_format.hpp"
#include "quadtune/core/strict_json.hpp"
#include "quadtune/io/scenario_json.hpp"
#include "quadtune/io/sha256.hpp"

namespace quadtune {

namespace {

// ---- The format (core/json_format.hpp): `quadtune schema --format disturbance_set` -------------

FormatPtr make_distribution_format() {
  return share(
      ObjectFormat("How a parameter is drawn (sim/distribution.hpp).", "distribution")
          .variants("type", "The distribution.",
                    {{"fixed", ObjectFormat("Always value.").number("value", Range::any(), "")},
                     {"uniform", ObjectFormat("Uniform on [low, high]; high >= low.")
                                     .number("low", Range::any(), "")
                                     .number("high", Range::any(), "")},
                     {"normal", ObjectFormat("Normal.")
                                    .number("mean", Range::any(), "")
                                    .number("std", Range::positive(), "Standard deviation.")},
                     {"truncated_normal",
                      ObjectFormat("Normal truncated to [low, high]; high > low, and [low, high] holds at least 1e-3 "
                                   "of the normal's probability.")
                          .number("mean", Range::any(), "")
                          .number("std", Range::positive(), "Standard deviation.")
                          .number("low", Range::any(), "")
                          .number("high", Range::any(), "")},
                     {"choice", ObjectFormat("One of the values, each as likely.")
                                    .raw("values", RawShape::non_empty_array, "The values (any JSON).",
                                         "must be a non-empty array")}}));
}

FormatPtr make_disturbance_set_format() {
  const FormatPtr parameter = share(
      ObjectFormat("One drawn parameter. Rules the loader also checks: the path names a value of the template "
                   "(a number unless drawn by choice), not the name, and no path is drawn twice.")
          .string("path", "JSON pointer into the template (RFC 6901), e.g. \"/mass_error\".")
          .object("distribution", make_distribution_format(), ""));
  const FormatPtr entry = share(
      ObjectFormat("A fixed scenario or a Monte Carlo generator. Every drawn sample must be a valid scenario.", "entry")
          .variants("type", "The kind of entry.",
                    {{"scenario", ObjectFormat("One fixed scenario.").object("scenario", scenario_format(), "")},
                     {"monte_carlo",
                      ObjectFormat("count samples of a template, sample j seeded with splitmix64(seed + j).")
                          .integer("seed", 0, kMaxScenarioSeed, "The generator's seed.")
                          .integer("count", 1, kMaxGeneratorCount, "Number of samples.")
                          .object("template", share(scenario_format()->without("seed", "template")),
                                  "A scenario without its seed.")
                          .objects("parameters", parameter, "The drawn parameters.")}}));
  return share(ObjectFormat("A named set of scenarios (problems/disturbances/*.json, docs/formats.md §4). Rule the "
                            "loader also checks: at most 1e6 scenarios in all.")
                   .constant("format", "quadtune.disturbance_set", "File format tag.")
                   .integer("version", kDisturbanceSetFormatVersion, kDisturbanceSetFormatVersion, "Format version.")
                   .non_empty_string("name", "Name of the set.")
                   .string("description", "Free text for people.")
                   .objects("entries", entry, "The entries, numbered in order into one index.")
                   .at_least(1, "must not be empty"));
}

// ---- Reading ------------------------------------------------------------------------------------

Distribution read_distribution(JsonReader r, std::vector<nlohmann::json>& choices) {
  Distribution d;
  switch (r.choice("type")) {
    case 0:
      d.kind = DistributionKind::fixed;
      d.value = r.number("value");
      break;
    case 1:
      d.kind = DistributionKind::uniform;
      d.low = r.number("low");
      d.high = r.number("high");
      if (d.high < d.low) r.fail("high", "must be >= low (" + describe_value(d.low) + ")");
      break;
    case 2:
      d.kind = DistributionKind::normal;
      d.mean = r.number("mean");
      d.std = r.number("std");
      break;
    case 3:
      d.kind = DistributionKind::truncated_normal;
      d.mean = r.number("mean");
      d.std = r.number("std");
      d.low = r.number("low");
      d.high = r.number("high");
      if (d.high <= d.low) r.fail("high", "must be > low (" + describe_value(d.low) + ")");
      if (!(d.truncation_mass() >= 1e-3))
        r.fail("low", "[low, high] must hold at least 1e-3 of the normal's probability (it holds " +
                          describe_value(d.truncation_mass()) + ")");
      break;
    default: {
      d.kind = DistributionKind::choice;
      const nlohmann::json& values = r.raw("values");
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


// Whether the pointer names a value of the template. nlohmann's contains() throws instead of
// answering false when a token cannot index the array it meets ("", "01", "-" or a name; fuzzing
// found "/disturbances//7/bias/0").
bool names_a_value(const nlohmann::json& j, const nlohmann::json::json_pointer& ptr) {
  try {
    return j.contains(ptr);
  } catch (const nlohmann::json::exception&) {
    return false;
  }
}

DisturbanceSetEntry read_generator(JsonReader& r, const std::string& pointer) {
  DisturbanceSetEntry e;
  e.pointer = pointer;
  e.generator = true;
  e.seed = static_cast<std::uint64_t>(r.integer("seed"));
  e.count = static_cast<int>(r.integer("count"));
  e.template_json = r.raw("template");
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
    if (param.path.empty() || !names_a_value(e.template_json, ptr))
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

const ObjectFormat& disturbance_set_format() {
  static const FormatPtr format = make_disturbance_set_format();
  return *format;
}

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

int DisturbanceSet::generator_count() const {
  return static_cast<int>(std::count_if(entries.begin(), entries.end(), [](const auto& e) { return e.generator; }));
}

DrawnScenario DisturbanceSet::draw_held_out(DrawPool pool, int i) const {
  const int generators = generator_count();
  if (generators == 0)
    throw std::invalid_argument(file + ": the set has no monte_carlo entry to draw held-out scenarios from");
  if (i < 0 || i >= kMaxPoolDraws) throw std::out_of_range("held-out draw " + std::to_string(i) + " of " + file);
  int g = i % generators;
  std::size_t entry = 0;
  while (!entries[entry].generator || g-- > 0) ++entry;
  const DisturbanceSetEntry& e = entries[entry];
  const int j = static_cast<int>(pool) * kPoolStride + i / generators;
  SampleSpec s = sample_spec(file, e, j, nullptr);
  DrawnScenario d;
  d.scenario = Scenario::realise_sample(s.spec, j);
  d.record = {{"set", name},     {"file", file},     {"sha256", sha256},       {"pool", pool == DrawPool::training ? "training" : "check"},
              {"draw", i},       {"entry", entry},   {"sample", j},            {"parameters", s.drawn}};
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
  const std::string bytes = read_input_file(path);  // a regular file of at most 16 MiB
  set.sha256 = sha256_hex(bytes);
  const nlohmann::json json = parse_json_text(bytes, path);  // strict: duplicate keys, depth, overflow
  if (!json.is_object()) throw InputError(path + ": must be a JSON object");
  JsonReader r(json, path, "", &disturbance_set_format());
  r.string("format");
  r.integer("version");
  set.name = r.string("name");
  set.description = r.string("description");
  const std::vector<JsonReader> entries = r.objects("entries");
  long total = 0;
  for (std::size_t i = 0; i < entries.size(); ++i) {
    JsonReader e = entries[i];
    const std::string pointer = r.pointer("entries") + "/" + std::to_string(i);
    DisturbanceSetEntry entry;
    if (e.choice("type") == 0) {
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
