// Disturbance sets and disturbance kinds, tested against their definitions (docs/formats.md §4,
// docs/plant.md §2): counter-based seeding makes scenario k a function of the set and k alone;
// strict loading names the file and the JSON path.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <thread>

#include "quadtune/core/strict_json.hpp"
#include "quadtune/io/disturbance_set.hpp"
#include "quadtune/io/scenario_json.hpp"
#include "quadtune/sim/distribution.hpp"
#include "test_support.hpp"

namespace quadtune {
namespace {

using nlohmann::json;

json set_json() {
  json tmpl = {{"name", "gen"},
               {"mass_error", 0.1},
               {"inertia_error", 0.1},
               {"disturbances", {{{"type", "bounded_channel"}, {"bound", {0.5, 0.5, 0.5, 0.5}}, {"frequency_radps", {0.5, 3.0}}}}}};
  json params = {
      {{"path", "/mass_error"}, {"distribution", {{"type", "uniform"}, {"low", 0.0}, {"high", 0.2}}}},
      {{"path", "/disturbances/0/bound/0"},
       {"distribution", {{"type", "truncated_normal"}, {"mean", 0.3}, {"std", 0.2}, {"low", 0.0}, {"high", 0.6}}}},
      {{"path", "/disturbances/0/bound/1"}, {"distribution", {{"type", "normal"}, {"mean", 5.0}, {"std", 0.1}}}},
      {{"path", "/disturbances/0/bound/2"}, {"distribution", {{"type", "fixed"}, {"value", 0.25}}}},
      {{"path", "/disturbances/0/frequency_radps"}, {"distribution", {{"type", "choice"}, {"values", {{0.5, 1.0}, {1.0, 4.0}}}}}}};
  return {{"format", "quadtune.disturbance_set"},
          {"version", 1},
          {"name", "test"},
          {"description", "a test set"},
          {"entries",
           {{{"type", "scenario"},
             {"scenario", {{"name", "fixed"}, {"seed", 3}, {"mass_error", 0.0}, {"inertia_error", 0.0}, {"disturbances", json::array()}}}},
            {{"type", "monte_carlo"}, {"seed", 77}, {"count", 40}, {"template", tmpl}, {"parameters", params}}}}};
}

std::string write_temp(const json& j, const std::string& name) {
  const auto path = std::filesystem::temp_directory_path() / ("quadtune_test_" + name + ".json");
  std::ofstream(path) << j.dump(2);
  return path.string();
}

// The record (less the file name) and the realised scenario's drawn values.
std::string drawn_text(const DisturbanceSet& set, int k) {
  DrawnScenario d = set.draw(k);
  d.record.erase("file");
  return d.record.dump() + scenario_to_json(d.scenario).dump();
}

TEST(DisturbanceSet, ScenarioKIsTheSameWhateverTheOrderAndThread) {
  const DisturbanceSet set = load_disturbance_set(write_temp(set_json(), "order"));
  ASSERT_EQ(set.size(), 41);
  std::vector<std::string> forward, backward(41), threaded(41);
  for (int k = 0; k < 41; ++k) forward.push_back(drawn_text(set, k));
  for (int k = 40; k >= 0; --k) backward[static_cast<std::size_t>(k)] = drawn_text(set, k);
  std::thread a([&] { for (int k = 0; k < 41; k += 2) threaded[static_cast<std::size_t>(k)] = drawn_text(set, k); });
  std::thread b([&] { for (int k = 39; k >= 1; k -= 2) threaded[static_cast<std::size_t>(k)] = drawn_text(set, k); });
  a.join();
  b.join();
  EXPECT_EQ(forward, backward);
  EXPECT_EQ(forward, threaded);
  // A set loaded again (or scenario k alone, first) gives the same scenario.
  const DisturbanceSet again = load_disturbance_set(write_temp(set_json(), "order2"));
  EXPECT_EQ(drawn_text(again, 17), forward[17]);
  // Different samples differ, and the record names what was drawn.
  EXPECT_NE(forward[1], forward[2]);
  const DrawnScenario d = set.draw(5);
  EXPECT_EQ(d.record["index"], 5);
  EXPECT_EQ(d.record["entry"], 1);
  EXPECT_EQ(d.record["sample"], 4);
  EXPECT_EQ(d.scenario.seed(), splitmix64(77 + 4));  // counter-based: seed_j = splitmix64(seed + j)
  EXPECT_EQ(d.scenario.name(), "gen#4");
  EXPECT_EQ(d.scenario.mass_error(), d.record["parameters"]["/mass_error"].get<double>());
  EXPECT_EQ(d.record["parameters"]["/disturbances/0/bound/2"], 0.25);
  const auto& bc = std::get<BoundedChannelDisturbance>(d.scenario.disturbances().at(0));
  EXPECT_EQ(bc.bound(1), d.record["parameters"]["/disturbances/0/bound/1"].get<double>());
  // The fixed entry is the scenario as written.
  EXPECT_EQ(set.draw(0).scenario.seed(), 3u);
  EXPECT_THROW(set.draw(41), std::out_of_range);
}

TEST(DisturbanceSet, DrawsFollowTheirDistributions) {
  const DisturbanceSet set = load_disturbance_set(write_temp(set_json(), "dist"));
  double lo = 1, hi = 0;
  int choice0 = 0;
  for (int k = 1; k < 41; ++k) {
    const json p = set.draw(k).record["parameters"];
    const double tn = p["/disturbances/0/bound/0"].get<double>();
    EXPECT_GE(tn, 0.0);
    EXPECT_LE(tn, 0.6);
    lo = std::min(lo, p["/mass_error"].get<double>());
    hi = std::max(hi, p["/mass_error"].get<double>());
    if (p["/disturbances/0/frequency_radps"] == json({0.5, 1.0})) ++choice0;
  }
  EXPECT_GE(lo, 0.0);
  EXPECT_LE(hi, 0.2);
  EXPECT_GT(choice0, 5);
  EXPECT_LT(choice0, 35);
  // Box-Muller: mean and standard deviation of many draws, within sampling error (5 sigma).
  ScenarioRng rng(12345);
  Distribution n;
  n.kind = DistributionKind::normal;
  n.mean = 2.0;
  n.std = 0.5;
  const int N = 200000;
  double s = 0, s2 = 0;
  for (int i = 0; i < N; ++i) {
    const double x = n.sample(rng);
    s += x;
    s2 += x * x;
  }
  const double mean = s / N, var = s2 / N - mean * mean;
  EXPECT_NEAR(mean, 2.0, 5 * 0.5 / std::sqrt(N));
  EXPECT_NEAR(std::sqrt(var), 0.5, 5 * 0.5 / std::sqrt(2.0 * N));
}

void expect_rejected(json j, const std::string& needle_pointer, const std::string& needle_rule, const std::string& name) {
  const std::string path = write_temp(j, name);
  try {
    load_disturbance_set(path);
    ADD_FAILURE() << "accepted: " << name;
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(path), std::string::npos) << m;
    EXPECT_NE(m.find(needle_pointer), std::string::npos) << m;
    EXPECT_NE(m.find(needle_rule), std::string::npos) << m;
  }
}

TEST(DisturbanceSet, StrictLoadingNamesTheFilePathAndRule) {
  json j = set_json();
  j["format"] = "quadtune.problem";
  expect_rejected(j, "/format", "quadtune.disturbance_set", "format");
  j = set_json();
  j["entries"][1]["count"] = 0;
  expect_rejected(j, "/entries/1/count", "out of range", "count");
  j = set_json();
  j["entries"][1]["colour"] = 1;
  expect_rejected(j, "/entries/1/colour", "unknown key", "unknown");
  j = set_json();
  j["entries"][1]["parameters"][0]["path"] = "/mass_eror";
  expect_rejected(j, "/entries/1/parameters/0/path", "names no value", "path");
  j = set_json();
  j["entries"][1]["parameters"][0]["distribution"]["high"] = -1.0;
  expect_rejected(j, "/entries/1/parameters/0/distribution/high", "must be >= low", "uniform");
  j = set_json();
  j["entries"][1]["parameters"][2]["distribution"]["std"] = 0.0;
  expect_rejected(j, "/entries/1/parameters/2/distribution/std", "out of range", "std");
  j = set_json();
  j["entries"][1]["template"]["seed"] = 4;
  expect_rejected(j, "/entries/1/template/seed", "not allowed", "seed");
  j = set_json();  // a draw that leaves the scenario's rule: mass_error in [0, 0.9]
  j["entries"][1]["parameters"][0]["distribution"]["high"] = 2.0;
  expect_rejected(j, "/entries/1/template/mass_error", "out of range", "drawn");
  j = set_json();
  j["entries"][0]["scenario"]["mass_error"] = -0.1;
  expect_rejected(j, "/entries/0/scenario/mass_error", "out of range", "fixed");
}

TEST(DisturbanceSet, ShippedSetsLoad) {
  for (const char* name : {"mild", "moderate", "severe", "paper"}) {
    const DisturbanceSet set = load_disturbance_set(test::source_path(std::string("problems/disturbances/") + name + ".json"));
    EXPECT_GT(set.size(), 0) << name;
    EXPECT_EQ(set.name, name);
  }
  // paper.json's first scenario is the paper problem's own scenario (problems/paper.json).
  const DisturbanceSet paper = load_disturbance_set(test::source_path("problems/disturbances/paper.json"));
  const DrawnScenario first = paper.draw(0);
  const auto& bc = std::get<BoundedChannelDisturbance>(first.scenario.disturbances().at(0));
  EXPECT_EQ(bc.bound, Eigen::Vector4d::Constant(0.5));
}

}  // namespace
}  // namespace quadtune
