#include "quadtune/io/requirements_file.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <utility>

#include "quadtune/io/sha256.hpp"

namespace quadtune {

namespace {

// ---- The format (core/json_format.hpp): `quadtune schema --format requirements` ----------------

// Every metric a requirement may name, in the order of the "metric" variants: the scenario metrics
// of position mode (a superset of attitude mode's), then the crash count.
std::vector<std::string> requirement_metrics() {
  std::vector<std::string> m = scenario_metric_names(FlightMode::position);
  m.push_back(kCrashedScenarios);
  m.push_back(kFailureProbability);
  return m;
}

// One table for every metric, so the schema states each range once; what depends on the metric is
// checked by read_requirement (and named in the description).
FormatPtr make_requirement_format() {
  return share(
      ObjectFormat("A bound on a statistic of one per-scenario metric, on the crash count, or on the probability "
                   "that a scenario fails (docs/formats.md §6). Rules the loader also checks: percentile is "
                   "required, except for crashed_scenarios, which takes none and whose max is a whole number of "
                   "scenarios in [0, 1000000], and failure_probability, which takes none, needs confidence and a max "
                   "in (0, 1); confidence only with failure_probability; x and y only in position mode; the same "
                   "metric and percentile at most once in a list.",
                   "requirement")
          .choice("metric", requirement_metrics(), "The metric bounded.")
          .number("percentile", Range::left_open(0.0, 100.0),
                  "Nearest rank, ceil(p N / 100); a crashed scenario ranks above every flown one.")
          .optional()
          .number("confidence", Range::open(0.0, 1.0),
                  "failure_probability only: the confidence of the one-sided Clopper-Pearson bound.")
          .optional()
          .number("max", Range::non_negative(1e9), "Largest value allowed, in the metric's unit."));
}

FormatPtr make_requirements_file_format() {
  return share(ObjectFormat("Requirements for quadtune validate --requirements (problems/requirements/*.json, "
                            "docs/formats.md §6).")
                   .constant("format", "quadtune.requirements", "File format tag.")
                   .integer("version", kRequirementsFormatVersion, kRequirementsFormatVersion, "Format version.")
                   .non_empty_string("name", "Name of the requirements.")
                   .string("description", "Free text for people.")
                   .objects("requirements", requirement_format(), "The requirements, all of which must hold.")
                   .at_least(1, "must hold at least one requirement"));
}

// ---- Reading ------------------------------------------------------------------------------------

Requirement read_requirement(JsonReader r, FlightMode mode) {
  Requirement q;
  q.metric = requirement_metrics()[r.choice("metric")];
  q.max = r.number("max");
  if (q.metric != kFailureProbability && r.has("confidence"))
    r.fail("confidence", "not allowed: only failure_probability has a confidence");
  if (q.metric == kFailureProbability) {
    if (r.has("percentile")) r.fail("percentile", "not allowed: failure_probability bounds the share of failing scenarios");
    if (!r.has("confidence")) r.fail("confidence", "missing required key (failure_probability states its confidence)");
    q.confidence = r.number("confidence");
    if (!(q.max > 0.0 && q.max < 1.0))
      r.fail("max", "value " + describe_value(q.max) + " is not a probability in (0, 1)");
  } else if (q.metric == kCrashedScenarios) {
    if (r.has("percentile")) r.fail("percentile", "not allowed: crashed_scenarios counts every crash");
    if (q.max != std::floor(q.max) || q.max > 1e6)
      r.fail("max", "value " + describe_value(q.max) +
                        " is not a crash count: crashed_scenarios takes a whole number of scenarios in [0, 1000000]");
  } else {
    const auto names = scenario_metric_names(mode);
    if (std::find(names.begin(), names.end(), q.metric) == names.end())
      r.fail("metric", "\"" + q.metric + "\" is not a metric of " + to_string(mode) + " mode (x and y are position mode's)");
    if (!r.has("percentile")) r.fail("percentile", "missing required key (every metric but crashed_scenarios has one)");
    q.percentile = r.number("percentile");
  }
  r.finish();
  return q;
}

}  // namespace

FormatPtr requirement_format() {
  static const FormatPtr format = make_requirement_format();
  return format;
}

const ObjectFormat& requirements_file_format() {
  static const FormatPtr format = make_requirements_file_format();
  return *format;
}

std::vector<Requirement> read_requirements(JsonReader& r, const std::string& key, FlightMode mode) {
  std::vector<Requirement> out;
  std::set<std::pair<std::string, double>> seen;
  int i = 0;
  for (JsonReader q : r.objects(key)) {
    out.push_back(read_requirement(q, mode));
    if (!seen.emplace(out.back().metric, out.back().percentile).second)
      r.fail_at(r.pointer(key) + "/" + std::to_string(i), "requires " + out.back().describe() + " a second time");
    ++i;
  }
  return out;
}

RequirementsFile load_requirements_file(const std::string& path, FlightMode mode) {
  RequirementsFile f;
  f.file = path;
  const std::string bytes = read_input_file(path);
  f.sha256 = sha256_hex(bytes);
  const nlohmann::json json = parse_json_text(bytes, path);
  JsonReader r(json, path, "", &requirements_file_format());
  r.string("format");
  r.integer("version");
  f.name = r.string("name");
  f.description = r.string("description");
  f.requirements = read_requirements(r, "requirements", mode);
  r.finish();
  return f;
}

}  // namespace quadtune
