// The files of quadtune validate (io/validation_files.hpp, io/requirements_file.hpp): metrics read
// back from a shard are the doubles that were written, shards partition the scenarios, merging
// refuses incomplete or mismatched shards, and requirement files are read strictly.
#include <gtest/gtest.h>

#include <cmath>

#include "quadtune/io/flight_files.hpp"
#include "quadtune/io/requirements_file.hpp"
#include "quadtune/io/validation_files.hpp"
#include "test_support.hpp"

namespace quadtune {
namespace {

using test::write_temp_file;

FlightMetrics awkward_metrics(bool crashed) {
  FlightMetrics m;
  m.channel_names = {"z", "roll", "pitch", "yaw", "x", "y"};
  for (int i = 0; i < 6; ++i)
    m.channel.push_back({0.1 / 3.0 + i, std::nextafter(1.0, 2.0) * (i + 1), std::sqrt(2.0) * i, 1e-300 * i,
                         i == 0 ? std::optional<double>(0.7 / 3.0) : std::nullopt,
                         i == 1 ? std::optional<double>(12.5) : std::nullopt});
  m.position_rms_error_m = 1.0 / 7.0;
  m.position_max_error_m = M_PI;
  m.control_effort_rms = Eigen::Vector4d(1.0 / 3.0, 2.0 / 3.0, 4.0 / 3.0, 5.0 / 3.0);
  m.chattering_total_variation = 123456.789012345;
  m.chattering_mean_squared_increment = 9.87654321e-7;
  m.saturation_time_s = 0.001;
  m.tilt_floor_time_s = 0.0;
  m.duration_s = 10.0;
  m.crashed = crashed;
  m.crash_time_s = crashed ? 3.141 : 0.0;
  m.crash_reason = crashed ? "tilt 1.5 rad beyond the limit 1.4, \"quoted\"" : "";
  return m;
}

TEST(ValidationFiles, MetricsReadBackAreTheDoublesWritten) {
  for (bool crashed : {false, true}) {
    const FlightMetrics m = awkward_metrics(crashed);
    const nlohmann::json j = nlohmann::json::parse(metrics_to_json(m).dump());
    const FlightMetrics back = metrics_from_json(j, "f.json", "/metrics");
    EXPECT_EQ(metrics_to_json(back).dump(), metrics_to_json(m).dump());
    EXPECT_EQ(back.channel_names, m.channel_names);
    for (std::size_t i = 0; i < m.channel.size(); ++i) {
      EXPECT_EQ(back.channel[i].rms_error, m.channel[i].rms_error);
      EXPECT_EQ(back.channel[i].iae, m.channel[i].iae);
      EXPECT_EQ(back.channel[i].settling_time_s, m.channel[i].settling_time_s);
    }
    EXPECT_EQ(back.chattering_mean_squared_increment, m.chattering_mean_squared_increment);
    EXPECT_EQ(back.crashed, crashed);
    EXPECT_EQ(back.crash_time_s, m.crash_time_s);
  }
  nlohmann::json broken = nlohmann::json::parse(metrics_to_json(awkward_metrics(false)).dump());
  broken["channels"]["roll"].erase("iae");
  QUADTUNE_EXPECT_INPUT_ERROR([&] { metrics_from_json(broken, "f.json", "/scenarios/3/metrics"); },
                              "f.json: /scenarios/3/metrics/channels/roll/iae: must be a number");
}

TEST(ValidationFiles, ShardsPartitionTheScenarios) {
  for (int count : {1, 7, 20, 1000}) {
    for (int shards : {1, 2, 3, 8}) {
      int expected_first = 0;
      for (int i = 1; i <= shards; ++i) {
        const auto [first, last] = shard_range(i, shards, count);
        EXPECT_EQ(first, expected_first);
        EXPECT_LE(last - first, count / shards + 1);
        EXPECT_GE(last - first, count / shards);
        expected_first = last;
      }
      EXPECT_EQ(expected_first, count);
    }
  }
}

ScenarioOutcome outcome(int index) {
  ScenarioOutcome o;
  o.index = index;
  o.drawn = {{"index", index}};
  o.scenario = {{"name", "s#" + std::to_string(index)}};
  o.metrics = awkward_metrics(index == 2);
  return o;
}

TEST(ValidationFiles, MergingNeedsEveryShardOnceWithTheSameInputs) {
  ValidationInputs inputs = {{"problem", {{"file", "p.json"}, {"sha256", "ab"}}}, {"count", 5}};
  auto shard_file = [&](int i, int n, const ValidationInputs& in) {
    const auto [first, last] = shard_range(i, n, 5);
    std::vector<ScenarioOutcome> outs;
    for (int k = first; k < last; ++k) outs.push_back(outcome(k));
    return write_temp_file("shard" + std::to_string(i) + "of" + std::to_string(n) + ".json", shard_json(in, i, n, outs));
  };
  const std::string s1 = shard_file(1, 2, inputs), s2 = shard_file(2, 2, inputs);
  const auto merged = merge_shards({load_shard(s2), load_shard(s1)});
  ASSERT_EQ(merged.size(), 5u);
  for (int k = 0; k < 5; ++k) {
    EXPECT_EQ(merged[static_cast<std::size_t>(k)].index, k);
    EXPECT_EQ(outcome_to_json(merged[static_cast<std::size_t>(k)]).dump(), outcome_to_json(outcome(k)).dump());
  }
  QUADTUNE_EXPECT_INPUT_ERROR([&] { merge_shards({load_shard(s1)}); }, "shard 2 of 2 is missing");
  QUADTUNE_EXPECT_INPUT_ERROR([&] { merge_shards({load_shard(s1), load_shard(s1)}); }, "shard 1 is given twice");
  ValidationInputs other = inputs;
  other["problem"]["sha256"] = "cd";
  const std::string s2_other = shard_file(2, 2, other);
  QUADTUNE_EXPECT_INPUT_ERROR([&] { merge_shards({load_shard(s1), load_shard(s2_other)}); }, "validates other inputs");
  QUADTUNE_EXPECT_INPUT_ERROR([&] { merge_shards({load_shard(s1), load_shard(shard_file(2, 3, inputs))}); },
                              "is one of 3 shards");
  QUADTUNE_EXPECT_INPUT_ERROR([&] { load_shard(write_temp_file("not_a_shard.json", "{\"format\": \"x\"}")); },
                              "not_a_shard.json: /format: must be \"quadtune.validation_shard\"");
}

// A shard is read by the rules of what validate writes: whole numbers where it writes them, and
// flight metrics >= 0 (each edit below was accepted and copied into the merged outputs before).
TEST(ValidationFiles, AShardOfWrongTypesOrNegativeMetricsIsRefused) {
  const ValidationInputs inputs = {{"count", 1}};
  const nlohmann::json shard = nlohmann::json::parse(shard_json(inputs, 1, 1, {outcome(0)}));
  auto refused = [&](const std::string& pointer, const nlohmann::json& value, const std::string& rule) {
    nlohmann::json edited = shard;
    edited[nlohmann::json::json_pointer(pointer)] = value;
    QUADTUNE_EXPECT_INPUT_ERROR([&] { load_shard(write_temp_file("edited_shard.json", edited.dump())); },
                                "edited_shard.json: " + pointer, rule);
  };
  EXPECT_EQ(load_shard(write_temp_file("edited_shard.json", shard.dump())).outcomes.size(), 1u);
  refused("/version", 1.0, "must be a whole number in [1, 1]");
  refused("/version", "1", "must be a whole number in [1, 1]");
  refused("/format", 7, "must be \"quadtune.validation_shard\"");
  refused("/shard", 2.5, "must be a whole number in [1, 1]");
  refused("/shards", 0, "must be a whole number in [1, 1000000]");
  refused("/scenarios/0/metrics/saturation_time_s", -1.0, "must be >= 0");
  refused("/scenarios/0/metrics/channels/z/iae", -0.5, "must be >= 0");
  refused("/scenarios/0/metrics/position_rms_error_m", -1e-9, "must be >= 0");
}

std::vector<Requirement> read_array(const std::string& array_json, FlightMode mode = FlightMode::position) {
  const nlohmann::json j = nlohmann::json::parse("{\"requirements\": " + array_json + "}");
  JsonReader r(j, "req.json", "", &requirements_file_format());
  return read_requirements(r, "requirements", mode);
}

TEST(RequirementsFile, ReadsPercentilesAndCrashCounts) {
  const auto r = read_array(R"([{"metric": "rms_error.x", "percentile": 99.5, "max": 0.2},
                                {"metric": "crashed_scenarios", "max": 3}])");
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r[0].metric, "rms_error.x");
  EXPECT_EQ(r[0].percentile, 99.5);
  EXPECT_EQ(r[0].max, 0.2);
  EXPECT_EQ(r[1].metric, kCrashedScenarios);
  EXPECT_EQ(r[1].max, 3.0);
}

TEST(RequirementsFile, RefusesWhatItCannotJudge) {
  QUADTUNE_EXPECT_INPUT_ERROR([] { read_array(R"([{"metric": "rms_error.x", "percentile": 95, "max": 1}])",
                                               FlightMode::attitude); },
                              "req.json: /requirements/0/metric", "rms_error.x");
  QUADTUNE_EXPECT_INPUT_ERROR([] { read_array(R"([{"metric": "rms_error.z", "percentile": 0, "max": 1}])"); },
                              "/requirements/0/percentile");
  QUADTUNE_EXPECT_INPUT_ERROR([] { read_array(R"([{"metric": "rms_error.z", "percentile": 100.5, "max": 1}])"); },
                              "/requirements/0/percentile");
  QUADTUNE_EXPECT_INPUT_ERROR([] { read_array(R"([{"metric": "rms_error.z", "percentile": 50, "max": -1}])"); },
                              "/requirements/0/max");
  QUADTUNE_EXPECT_INPUT_ERROR([] { read_array(R"([{"metric": "crashed_scenarios", "percentile": 50, "max": 0}])"); },
                              "/requirements/0/percentile: not allowed");
  QUADTUNE_EXPECT_INPUT_ERROR([] { read_array(R"([{"metric": "crashed_scenarios", "max": 0.5}])"); },
                              "/requirements/0/max", "not a crash count");
  QUADTUNE_EXPECT_INPUT_ERROR([] { read_array(R"([{"metric": "rms_error.z", "max": 0.5}])"); },
                              "/requirements/0/percentile: missing required key");
  QUADTUNE_EXPECT_INPUT_ERROR([] { read_array(R"([{"metric": "rms_error.z", "percentile": 95, "max": 1},
                                                  {"metric": "rms_error.z", "percentile": 95, "max": 2}])"); },
                              "/requirements/1", "a second time");
  QUADTUNE_EXPECT_INPUT_ERROR([] { read_array("[]"); }, "/requirements: must hold at least one requirement");
  QUADTUNE_EXPECT_INPUT_ERROR([] { read_array(R"([{"metric": "rms_error.z", "percentile": 95}])"); },
                              "/requirements/0/max");
  QUADTUNE_EXPECT_INPUT_ERROR([] { read_array(R"([{"metric": "failure_probability", "max": 0.05}])"); },
                              "/requirements/0/confidence: missing required key");
  QUADTUNE_EXPECT_INPUT_ERROR(
      [] { read_array(R"([{"metric": "failure_probability", "confidence": 0.95, "percentile": 95, "max": 0.05}])"); },
      "/requirements/0/percentile: not allowed");
  QUADTUNE_EXPECT_INPUT_ERROR([] { read_array(R"([{"metric": "failure_probability", "confidence": 0.95, "max": 1}])"); },
                              "/requirements/0/max", "not a probability in (0, 1)");
  QUADTUNE_EXPECT_INPUT_ERROR([] { read_array(R"([{"metric": "failure_probability", "confidence": 1, "max": 0.05}])"); },
                              "/requirements/0/confidence");
  QUADTUNE_EXPECT_INPUT_ERROR(
      [] { read_array(R"([{"metric": "rms_error.z", "percentile": 95, "confidence": 0.9, "max": 1}])"); },
      "/requirements/0/confidence: not allowed");
}

TEST(RequirementsFile, AFileNamesItsFormat) {
  const std::string ok = write_temp_file("req.json", R"({"format": "quadtune.requirements", "version": 1,
    "name": "strict", "description": "d", "requirements": [{"metric": "crashed_scenarios", "max": 0}]})");
  const RequirementsFile f = load_requirements_file(ok, FlightMode::attitude);
  EXPECT_EQ(f.name, "strict");
  EXPECT_EQ(f.sha256.size(), 64u);
  const std::string bad = write_temp_file("bad.json", R"({"format": "quadtune.problem", "version": 1})");
  QUADTUNE_EXPECT_INPUT_ERROR([&] { load_requirements_file(bad, FlightMode::attitude); },
                              "bad.json: /format: value \"quadtune.problem\" must be \"quadtune.requirements\"");
}


// The evidence bound against its definition and the known sample sizes of 95 %/95 % (Wilks): 0
// failures need 59 scenarios, 1 failure 93, 2 failures 124.
TEST(Evidence, ClopperPearsonBoundAndTheScenariosA95Per95VerdictNeeds) {
  EXPECT_LT(failure_probability_bound(0, 59, 0.95), 0.05);
  EXPECT_GT(failure_probability_bound(0, 58, 0.95), 0.05);
  EXPECT_LT(failure_probability_bound(1, 93, 0.95), 0.05);
  EXPECT_GT(failure_probability_bound(1, 92, 0.95), 0.05);
  EXPECT_LT(failure_probability_bound(2, 124, 0.95), 0.05);
  EXPECT_GT(failure_probability_bound(2, 123, 0.95), 0.05);
  EXPECT_EQ(failure_probability_bound(5, 5, 0.95), 1.0);
  // At the bound p, P(X <= f | n, p) = 1 - confidence, summed here term by term.
  for (const auto& [f, n] : {std::pair{0, 20}, std::pair{3, 200}, std::pair{13, 200}}) {
    const double p = failure_probability_bound(f, n, 0.95);
    double cdf = 0.0, term = std::pow(1.0 - p, n);  // k = 0
    for (int k = 0; k <= f; ++k) {
      cdf += term;
      term *= (n - k) / (k + 1.0) * p / (1.0 - p);
    }
    EXPECT_NEAR(cdf, 0.05, 1e-9) << f << " of " << n;
  }
}

// n flights, the first `failing` of them above a p50 bound on the position error (one flight
// each breaks it on its own flight), the rest within it.
std::vector<ScenarioOutcome> flights(int n, int failing) {
  std::vector<ScenarioOutcome> out;
  for (int k = 0; k < n; ++k) {
    ScenarioOutcome o = outcome(k);
    o.metrics = awkward_metrics(false);
    o.metrics.position_rms_error_m = k < failing ? 2.0 : 0.5;
    out.push_back(o);
  }
  return out;
}

// failure_probability is judged over the scenarios that fail: 0 of 59 and 1 of 93 pass at 5 %/95 %;
// 58 and 92 are too few ("not enough evidence": fewer failed than 5 % of them); 3 of 59 fail
// outright (3 >= 0.05 x 59), as does thin evidence beside a broken bound on a metric.
TEST(Evidence, AFailureProbabilityRequirementPassesOnEnoughScenariosOnly) {
  const std::vector<Requirement> req = read_array(R"([{"metric": "position_rms_error_m", "percentile": 50, "max": 1},
      {"metric": "failure_probability", "confidence": 0.95, "max": 0.05}])");
  auto verdict = [&](int n, int failing) { return judge(flights(n, failing), req, FlightMode::position, 10.0); };
  const ValidationVerdict enough = verdict(59, 0);
  EXPECT_STREQ(enough.name(), "pass");
  EXPECT_EQ(*enough.requirements[1].value, failure_probability_bound(0, 59, 0.95));
  EXPECT_STREQ(verdict(93, 1).name(), "pass");
  EXPECT_EQ(verdict(93, 1).failed, 1);
  for (const auto& [n, failing] : {std::pair{58, 0}, std::pair{92, 1}}) {
    const ValidationVerdict thin = verdict(n, failing);
    EXPECT_STREQ(thin.name(), "not_enough_evidence") << n;
    EXPECT_TRUE(thin.requirements[0].holds);
    EXPECT_FALSE(thin.requirements[1].holds);
  }
  EXPECT_STREQ(verdict(59, 3).name(), "fail");
  EXPECT_STREQ(verdict(58, 40).name(), "fail");  // p50 broken
  // The confidence is the requirement's: 0 of 59 bounds it by 5 % at 95 % but not at 99 %.
  std::vector<Requirement> strict = req;
  strict[1].confidence = 0.99;
  EXPECT_STREQ(judge(flights(59, 0), strict, FlightMode::position, 10.0).name(), "not_enough_evidence");
  EXPECT_EQ(scenarios_needed(0.05, 0.95), 59);
  EXPECT_EQ(scenarios_needed(0.01, 0.99), 459);
  EXPECT_EQ(scenarios_needed(0.05, 0.99), 90);
}

}  // namespace
}  // namespace quadtune
