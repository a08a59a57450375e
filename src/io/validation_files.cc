#include "quadtune/io/validation_files.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>

#include "quadtune/core/strict_json.hpp"
#include "quadtune/io/csv.hpp"
#include "quadtune/io/flight_files.hpp"

namespace quadtune {

namespace {

constexpr std::size_t kMaxShardBytes = std::size_t{1} << 30;

nlohmann::ordered_json number_or_null(double x) {
  return std::isfinite(x) ? nlohmann::ordered_json(x) : nlohmann::ordered_json();
}

template <typename T>
nlohmann::ordered_json optional_json(const std::optional<T>& x) {
  return x ? nlohmann::ordered_json(*x) : nlohmann::ordered_json();
}

// A JSON value of nlohmann::json (sorted keys) as an ordered_json with the same (sorted) order.
nlohmann::ordered_json ordered(const nlohmann::json& j) { return nlohmann::ordered_json::parse(j.dump()); }

std::string csv_string(const std::string& s) {
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::vector<ScenarioMetrics> metrics_view(const std::vector<ScenarioOutcome>& outcomes) {
  std::vector<ScenarioMetrics> v;
  for (const ScenarioOutcome& o : outcomes) v.push_back({o.index, &o.metrics});
  return v;
}

}  // namespace

nlohmann::ordered_json requirement_json(const RequirementResult& r) {
  nlohmann::ordered_json j;
  j["requirement"] = r.requirement.describe();
  j["metric"] = r.requirement.metric;
  if (r.requirement.metric != kCrashedScenarios && !r.requirement.is_evidence())
    j["percentile"] = r.requirement.percentile;
  if (r.requirement.is_evidence()) j["confidence"] = r.requirement.confidence;
  j["max"] = r.requirement.max;
  j["holds"] = r.holds;
  j["value"] = optional_json(r.value);
  j["scenario"] = r.scenario >= 0 ? nlohmann::ordered_json(r.scenario) : nlohmann::ordered_json();
  j["margin"] = optional_json(r.margin);
  j["relative_margin"] = optional_json(r.relative_margin);
  return j;
}

namespace {

nlohmann::ordered_json summary_json(const MetricSummary& s) {
  auto index = [](int k) { return k >= 0 ? nlohmann::ordered_json(k) : nlohmann::ordered_json(); };
  return {{"count", s.count},
          {"mean", number_or_null(s.mean)},
          {"p50", number_or_null(s.p50)},
          {"p50_scenario", index(s.p50_scenario)},
          {"p95", number_or_null(s.p95)},
          {"p95_scenario", index(s.p95_scenario)},
          {"p99", number_or_null(s.p99)},
          {"p99_scenario", index(s.p99_scenario)},
          {"worst", number_or_null(s.worst)},
          {"worst_scenario", index(s.worst_scenario)}};
}

[[noreturn]] void bad(const std::string& file, const std::string& pointer, const std::string& message) {
  throw InputError(file + ": " + (pointer.empty() ? "/" : pointer) + ": " + message);
}

double number_at(const nlohmann::json& j, const std::string& key, const std::string& file, const std::string& pointer) {
  if (!j.is_object() || !j.contains(key) || !j.at(key).is_number())
    bad(file, pointer + "/" + key, "must be a number");
  return j.at(key).get<double>();
}

}  // namespace

bool ValidationVerdict::passed() const {
  return std::all_of(requirements.begin(), requirements.end(), [](const RequirementResult& r) { return r.holds; });
}

bool ValidationVerdict::not_enough_evidence() const {
  return !passed() && std::all_of(requirements.begin(), requirements.end(), [this](const RequirementResult& r) {
    return r.holds || wants_more_scenarios(r);
  });
}

bool ValidationVerdict::wants_more_scenarios(const RequirementResult& r) const {
  return r.requirement.is_evidence() && !r.holds && failed < r.requirement.max * scenarios;
}

const char* ValidationVerdict::name() const {
  return passed() ? "pass" : not_enough_evidence() ? "not_enough_evidence" : "fail";
}

int scenarios_needed(double max_probability, double confidence) {
  int n = static_cast<int>(std::ceil(std::log1p(-confidence) / std::log1p(-max_probability)));
  while (n > 1 && failure_probability_bound(0, n - 1, confidence) <= max_probability) --n;  // rounding at the edge
  while (failure_probability_bound(0, n, confidence) > max_probability) ++n;
  return std::max(n, 1);
}

double failure_probability_bound(int failed, int scenarios, double confidence) {
  if (failed >= scenarios) return 1.0;
  // P(X <= f | n, p), summed in log space; decreasing in p: bisection for the p where it is 1 - c.
  const auto cdf = [&](double p) {
    double sum = 0.0;
    for (int k = 0; k <= failed; ++k)
      sum += std::exp(std::lgamma(scenarios + 1.0) - std::lgamma(k + 1.0) - std::lgamma(scenarios - k + 1.0) +
                      k * std::log(p) + (scenarios - k) * std::log1p(-p));
    return sum;
  };
  if (failed == 0) return 1.0 - std::pow(1.0 - confidence, 1.0 / scenarios);
  double lo = 0.0, hi = 1.0;
  for (int i = 0; i < 200 && hi - lo > 1e-15; ++i) {
    const double middle = 0.5 * (lo + hi);
    (cdf(middle) > 1.0 - confidence ? lo : hi) = middle;
  }
  return hi;
}

ValidationVerdict judge(const std::vector<ScenarioOutcome>& outcomes, const std::vector<Requirement>& requirements,
                        FlightMode mode, double planned_duration_s) {
  ValidationVerdict v;
  v.scenarios = static_cast<int>(outcomes.size());
  const std::vector<ScenarioMetrics> view = metrics_view(outcomes);
  for (const Requirement& r : requirements) {
    RequirementResult result;
    if (!r.is_evidence()) result = evaluate(r, view);
    v.requirements.push_back(result);  // evidence: judged below, over the failures
  }
  v.aggregates = summarise(view, mode);
  double worst = std::numeric_limits<double>::infinity();
  for (const ScenarioOutcome& o : outcomes) {
    v.crashed += o.metrics.crashed ? 1 : 0;
    v.failed += tightest_margin(requirements, o.metrics) < 0.0 ? 1 : 0;  // -inf for a crash
    const double score = severity_score(requirements, o.metrics, planned_duration_s);
    if (v.worst_scenario < 0 || score < worst) {
      worst = score;
      v.worst_scenario = o.index;
    }
  }
  for (std::size_t i = 0; i < requirements.size(); ++i) {
    const Requirement& q = requirements[i];
    if (!q.is_evidence()) continue;
    RequirementResult& r = v.requirements[i];
    r.requirement = q;
    r.value = v.scenarios > 0 ? failure_probability_bound(v.failed, v.scenarios, q.confidence) : 1.0;
    r.margin = q.max - *r.value;
    r.relative_margin = *r.margin / q.max;
    r.holds = *r.value <= q.max;
  }
  return v;
}

nlohmann::ordered_json outcome_to_json(const ScenarioOutcome& o) {
  return {{"index", o.index}, {"drawn", ordered(o.drawn)}, {"scenario", ordered(o.scenario)},
          {"metrics", metrics_to_json(o.metrics)}};
}

std::string validation_json(const ValidationInputs& inputs, const ValidationVerdict& verdict, const std::string& tool,
                            const nlohmann::ordered_json& worst_case, const nlohmann::ordered_json& margins) {
  nlohmann::ordered_json j;
  j["format"] = "quadtune.validation";
  j["version"] = kValidationFormatVersion;
  j["tool"] = tool;
  j["verdict"] = verdict.name();
  j["inputs"] = inputs;
  j["crashed_scenarios"] = verdict.crashed;
  const int n = inputs.value("count", 0);
  j["evidence"] = {{"scenarios", n},
                   {"failed_scenarios", verdict.failed},
                   {"confidence", kEvidenceConfidence},
                   {"failure_probability_bound", n > 0 ? failure_probability_bound(verdict.failed, n, kEvidenceConfidence) : 1.0}};
  j["worst_scenario"] = verdict.worst_scenario;
  j["requirements"] = nlohmann::ordered_json::array();
  for (const RequirementResult& r : verdict.requirements) j["requirements"].push_back(requirement_json(r));
  j["aggregates"] = nlohmann::ordered_json::object();
  for (const MetricSummary& s : verdict.aggregates) j["aggregates"][s.metric] = summary_json(s);
  if (!worst_case.is_null()) j["worst_case"] = worst_case;
  if (!margins.is_null()) j["margins"] = margins;
  return j.dump(2) + "\n";
}

std::string scenarios_json(const ValidationInputs& inputs, const std::vector<ScenarioOutcome>& outcomes) {
  nlohmann::ordered_json j;
  j["format"] = "quadtune.validation_scenarios";
  j["version"] = kValidationFormatVersion;
  j["inputs"] = inputs;
  j["scenarios"] = nlohmann::ordered_json::array();
  for (const ScenarioOutcome& o : outcomes) j["scenarios"].push_back(outcome_to_json(o));
  return j.dump(1) + "\n";
}

std::string scenarios_csv(const std::vector<ScenarioOutcome>& outcomes, FlightMode mode) {
  const std::vector<std::string> metrics = scenario_metric_names(mode);
  std::set<std::string> parameters;
  for (const ScenarioOutcome& o : outcomes)
    if (o.drawn.contains("parameters"))
      for (const auto& [path, value] : o.drawn.at("parameters").items()) parameters.insert(path);
  std::vector<std::string> header = {"index", "name", "crashed", "crash_time_s", "crash_reason"};
  header.insert(header.end(), metrics.begin(), metrics.end());
  for (const std::string& p : parameters) header.push_back("parameter:" + p);
  std::string out = csv_header(header);
  for (const ScenarioOutcome& o : outcomes) {
    const FlightMetrics& m = o.metrics;
    out += std::to_string(o.index);
    out += ',';
    out += csv_string(o.scenario.value("name", ""));
    out += m.crashed ? ",1," : ",0,";
    if (m.crashed) out += format_number(m.crash_time_s);
    out += ',';
    out += csv_string(m.crash_reason);
    for (const std::string& name : metrics) {
      out += ',';
      out += format_number(scenario_metric(m, name));
    }
    for (const std::string& p : parameters) {
      out += ',';
      if (!o.drawn.contains("parameters") || !o.drawn.at("parameters").contains(p)) continue;
      const nlohmann::json& v = o.drawn.at("parameters").at(p);
      out += v.is_number() ? format_number(v.get<double>()) : csv_string(v.dump());
    }
    out += '\n';
  }
  return out;
}

std::string aggregates_csv(const ValidationVerdict& verdict) {
  // Appended piece by piece: GCC 12 warns falsely (-Wrestrict) on "," + std::string chains.
  std::string out = "metric,count,mean,p50,p95,p99,worst,worst_scenario\n";
  for (const MetricSummary& s : verdict.aggregates) {
    out += s.metric;
    out += ',';
    out += std::to_string(s.count);
    for (double x : {s.mean, s.p50, s.p95, s.p99, s.worst}) {
      out += ',';
      if (std::isfinite(x)) out += format_number(x);
    }
    out += ',';
    if (s.worst_scenario >= 0) out += std::to_string(s.worst_scenario);
    out += '\n';
  }
  return out;
}

std::pair<int, int> shard_range(int shard, int shards, int count) {
  const auto edge = [&](int i) { return static_cast<int>(static_cast<long long>(count) * i / shards); };
  return {edge(shard - 1), edge(shard)};
}

std::string shard_json(const ValidationInputs& inputs, int shard, int shards, const std::vector<ScenarioOutcome>& outcomes) {
  nlohmann::ordered_json j;
  j["format"] = "quadtune.validation_shard";
  j["version"] = kValidationFormatVersion;
  j["shard"] = shard;
  j["shards"] = shards;
  j["inputs"] = inputs;
  j["scenarios"] = nlohmann::ordered_json::array();
  for (const ScenarioOutcome& o : outcomes) j["scenarios"].push_back(outcome_to_json(o));
  return j.dump(1) + "\n";
}

FlightMetrics metrics_from_json(const nlohmann::json& j, const std::string& file, const std::string& pointer) {
  FlightMetrics m;
  if (!j.is_object()) bad(file, pointer, "must be an object of flight metrics");
  // Every metric a flight writes is a length, an angle, a time, an effort or a variation: >= 0.
  auto num = [&](const nlohmann::json& obj, const std::string& key, const std::string& at) {
    const double v = number_at(obj, key, file, at);
    if (!(v >= 0.0)) bad(file, at + "/" + key, "value " + describe_value(v) + " must be >= 0 (a flight metric)");
    return v;
  };
  m.duration_s = num(j, "duration_s", pointer);
  if (!j.contains("crashed") || !j.at("crashed").is_boolean()) bad(file, pointer + "/crashed", "must be true or false");
  m.crashed = j.at("crashed").get<bool>();
  if (m.crashed) m.crash_time_s = num(j, "crash_time_s", pointer);
  if (!j.contains("crash_reason") || !j.at("crash_reason").is_string())
    bad(file, pointer + "/crash_reason", "must be a string");
  m.crash_reason = j.at("crash_reason").get<std::string>();
  const std::string cp = pointer + "/channels";
  if (!j.contains("channels") || !j.at("channels").is_object()) bad(file, cp, "must be an object");
  for (const char* name : {"z", "roll", "pitch", "yaw", "x", "y"}) {
    if (!j.at("channels").contains(name)) continue;
    const nlohmann::json& c = j.at("channels").at(name);
    const std::string at = cp + "/" + name;
    ChannelMetrics ch{num(c, "rms_error", at), num(c, "max_abs_error", at), num(c, "iae", at), num(c, "itae", at), {}, {}};
    if (c.contains("settling_time_s") && !c.at("settling_time_s").is_null()) ch.settling_time_s = num(c, "settling_time_s", at);
    if (c.contains("overshoot_percent") && !c.at("overshoot_percent").is_null())
      ch.overshoot_percent = number_at(c, "overshoot_percent", file, at);
    m.channel_names.emplace_back(name);
    m.channel.push_back(ch);
  }
  m.position_rms_error_m = num(j, "position_rms_error_m", pointer);
  m.position_max_error_m = num(j, "position_max_error_m", pointer);
  const std::string ep = pointer + "/control_effort_rms";
  if (!j.contains("control_effort_rms")) bad(file, ep, "must be an object");
  const nlohmann::json& e = j.at("control_effort_rms");
  m.control_effort_rms = {num(e, "u_z_N", ep), num(e, "u_roll_Nm", ep), num(e, "u_pitch_Nm", ep), num(e, "u_yaw_Nm", ep)};
  const std::string chp = pointer + "/chattering";
  if (!j.contains("chattering")) bad(file, chp, "must be an object");
  m.chattering_total_variation = num(j.at("chattering"), "total_variation_radps_per_s", chp);
  m.chattering_mean_squared_increment = num(j.at("chattering"), "mean_squared_increment_radps2", chp);
  m.saturation_time_s = num(j, "saturation_time_s", pointer);
  m.tilt_floor_time_s = num(j, "tilt_floor_time_s", pointer);
  return m;
}

Shard load_shard(const std::string& path) { return shard_from_text(read_input_file(path, kMaxShardBytes), path); }

Shard shard_from_text(const std::string& text, const std::string& path) {
  const nlohmann::json j = parse_json_text(text, path);
  if (!j.is_object() || !j.contains("format") || j.at("format") != "quadtune.validation_shard")
    bad(path, "/format", "must be \"quadtune.validation_shard\" (a file written by quadtune validate --shard)");
  // Whole numbers: 1.0 or "1" is not a version, 2.5 not a shard.
  const auto whole = [&](const char* key, long lo, long hi) {
    if (!j.contains(key) || !j.at(key).is_number_integer() || j.at(key).get<long>() < lo || j.at(key).get<long>() > hi)
      bad(path, std::string("/") + key, "must be a whole number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return static_cast<int>(j.at(key).get<long>());
  };
  whole("version", kValidationFormatVersion, kValidationFormatVersion);
  Shard s;
  s.file = path;
  s.shards = whole("shards", 1, 1000000);
  s.shard = whole("shard", 1, s.shards);
  if (!j.contains("inputs") || !j.at("inputs").is_object()) bad(path, "/inputs", "must be an object");
  s.inputs = ordered(j.at("inputs"));
  if (!j.contains("scenarios") || !j.at("scenarios").is_array()) bad(path, "/scenarios", "must be an array");
  for (std::size_t i = 0; i < j.at("scenarios").size(); ++i) {
    const nlohmann::json& o = j.at("scenarios").at(i);
    const std::string at = "/scenarios/" + std::to_string(i);
    ScenarioOutcome out;
    if (!o.is_object() || !o.contains("index") || !o.at("index").is_number_integer())
      bad(path, at + "/index", "must be an integer");
    out.index = o.at("index").get<int>();
    if (!o.contains("drawn") || !o.contains("scenario") || !o.contains("metrics"))
      bad(path, at, "must hold index, drawn, scenario and metrics");
    out.drawn = o.at("drawn");
    out.scenario = o.at("scenario");
    out.metrics = metrics_from_json(o.at("metrics"), path, at + "/metrics");
    s.outcomes.push_back(std::move(out));
  }
  return s;
}

std::vector<ScenarioOutcome> merge_shards(const std::vector<Shard>& shards) {
  if (shards.empty()) throw InputError("merge: no shard files given");
  const Shard& first = shards.front();
  std::map<int, const Shard*> by_number;
  for (const Shard& s : shards) {
    if (s.inputs != first.inputs)
      throw InputError(s.file + ": /inputs: validates other inputs than " + first.file + " (problem, gain set, "
                       "scenarios, count or requirements differ)");
    if (s.shards != first.shards)
      throw InputError(s.file + ": /shards: is one of " + std::to_string(s.shards) + " shards, " + first.file +
                       " one of " + std::to_string(first.shards));
    if (!by_number.emplace(s.shard, &s).second)
      throw InputError(s.file + ": /shard: shard " + std::to_string(s.shard) + " is given twice");
  }
  for (int i = 1; i <= first.shards; ++i)
    if (!by_number.count(i))
      throw InputError("merge: shard " + std::to_string(i) + " of " + std::to_string(first.shards) + " is missing");
  const int count = first.inputs.value("count", -1);
  std::vector<ScenarioOutcome> all;
  for (const auto& [number, shard] : by_number) {
    const auto [lo, hi] = shard_range(number, first.shards, count);
    if (static_cast<int>(shard->outcomes.size()) != hi - lo)
      throw InputError(shard->file + ": /scenarios: shard " + std::to_string(number) + " must hold scenarios " +
                       std::to_string(lo) + ".." + std::to_string(hi - 1));
    for (std::size_t i = 0; i < shard->outcomes.size(); ++i) {
      if (shard->outcomes[i].index != lo + static_cast<int>(i))
        throw InputError(shard->file + ": /scenarios/" + std::to_string(i) + "/index: must be " +
                         std::to_string(lo + static_cast<int>(i)));
      all.push_back(shard->outcomes[i]);
    }
  }
  return all;
}

}  // namespace quadtune
