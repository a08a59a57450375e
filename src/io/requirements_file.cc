#include "quadtune/io/requirements_file.hpp"

#include <set>
#include <utility>

#include "quadtune/io/sha256.hpp"

namespace quadtune {

namespace {

Requirement read_requirement(JsonReader r, const std::vector<std::string>& metrics) {
  Requirement q;
  q.metric = metrics[r.choice("metric", metrics)];
  if (q.metric == kCrashedScenarios) {
    if (r.has("percentile")) r.fail("percentile", "not allowed: crashed_scenarios counts every crash");
    q.max = static_cast<double>(r.integer("max", 0, 1000000));
  } else {
    q.percentile = r.number("percentile", Range::left_open(0.0, 100.0));
    q.max = r.number("max", Range::non_negative(1e9));
  }
  r.finish();
  return q;
}

}  // namespace

std::vector<Requirement> read_requirements(JsonReader& r, const std::string& key, FlightMode mode) {
  std::vector<std::string> metrics = scenario_metric_names(mode);
  metrics.push_back(kCrashedScenarios);
  std::vector<Requirement> out;
  std::set<std::pair<std::string, double>> seen;
  int i = 0;
  for (JsonReader q : r.objects(key)) {
    out.push_back(read_requirement(q, metrics));
    if (!seen.emplace(out.back().metric, out.back().percentile).second)
      r.fail_at(r.pointer(key) + "/" + std::to_string(i), "requires " + out.back().describe() + " a second time");
    ++i;
  }
  if (out.empty()) r.fail(key, "must hold at least one requirement");
  return out;
}

RequirementsFile load_requirements_file(const std::string& path, FlightMode mode) {
  RequirementsFile f;
  f.file = path;
  const std::string bytes = read_input_file(path);
  f.sha256 = sha256_hex(bytes);
  const nlohmann::json json = parse_json_text(bytes, path);
  JsonReader r(json, path);
  if (r.string("format") != "quadtune.requirements") r.fail("format", "must be \"quadtune.requirements\"");
  r.integer("version", kRequirementsFormatVersion, kRequirementsFormatVersion);
  f.name = r.string("name");
  if (f.name.empty()) r.fail("name", "must not be empty");
  f.description = r.string("description");
  f.requirements = read_requirements(r, "requirements", mode);
  r.finish();
  return f;
}

}  // namespace quadtune
