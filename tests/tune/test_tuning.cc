// The tuner: the cost's residual form, its Jet gradient, optimizers on a known optimum, crashes,
// reproducibility and the search space's strict loading.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>

#include "quadtune/io/gain_set_file.hpp"
#include "quadtune/io/problem_file.hpp"
#include "quadtune/tune/tuner.hpp"
#include "test_support.hpp"

namespace quadtune {
namespace {

using nlohmann::json;

json paper_json() {
  json j = JsonReader::parse_file(test::source_path("problems/paper.json"));
  j["airframe"] = test::source_path("problems/airframes/paper.json");
  j["gain_set"] = test::source_path("problems/gainsets/paper_nntsmc.json");
  return j;
}

std::string write_problem(const json& j, const std::string& name) {
  const std::string path = testing::TempDir() + "/" + name + ".json";
  std::ofstream(path) << j.dump(2);
  return path;
}

json sine(double amplitude) {
  return {{"type", "sines"}, {"offset", 0.0}, {"terms", {{{"amplitude", amplitude}, {"frequency_radps", 1.0}, {"phase_rad", 0.0}}}}};
}
json hold() { return {{"type", "hold"}, {"value", 0.0}}; }

json gain(const std::string& name, std::vector<std::string> channels, double lo, double hi, bool log) {
  return {{"gain", name}, {"channels", channels}, {"bounds", {lo, hi}}, {"scale", log ? "log" : "linear"}};
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

TEST(Explore, Timing) {
  json j = paper_json();
  j["flight"]["duration_s"] = 2.0;
  j["tuning"]["training_scenarios"]["count"] = 1;
  j["tuning"]["search_space"] = {gain("beta", {"z"}, 0.5, 20, true), gain("beta", {"roll", "pitch"}, 1, 50, true),
                                 gain("Gamma", {"z", "roll", "pitch", "yaw"}, 1, 1000, true),
                                 gain("boundary_layer", {"z"}, 0.005, 0.5, true)};
  Problem problem = load_problem(write_problem(j, "explore"));
  problem.gain_set.structure.switching = SwitchingFunction::tanh;
  problem.gain_set.structure.power_smoothing = 1e-3;
  const TuningSpec spec = read_tuning_spec(problem);
  const TuningCost cost(problem, spec, 1);
  auto t0 = std::chrono::steady_clock::now();
  Evaluation e = cost.evaluate(cost.start(), false);
  std::printf("double eval %.4f s cost %.6f sat %.4g crash %g\n", seconds_since(t0), e.cost, e.terms.saturation, e.terms.crash);
  { const auto& n = cost.context().normalisers;
    std::printf("start terms track %.6f effort %.6f chatter %.6f | n.track %g %g %g %g n.effort %g %g %g %g n.chatter %g\n", e.terms.track, e.terms.effort, e.terms.chatter,
      n.track(0), n.track(1), n.track(2), n.track(3), n.effort(0), n.effort(1), n.effort(2), n.effort(3), n.chatter); }
  t0 = std::chrono::steady_clock::now();
  Evaluation g = cost.evaluate(cost.start(), true);
  std::printf("jet eval %.4f s cost %.6f grad %g %g %g %g\n", seconds_since(t0), g.cost, g.gradient[0], g.gradient[1], g.gradient[2], g.gradient[3]);
  for (double th : {0.0, 0.2, 0.4, 0.6, 0.8, 1.0}) {
    std::vector<double> x = cost.start();
    for (auto& v : x) v = th;
    Evaluation ee = cost.evaluate(x, false);
    std::printf("theta %.2f cost %.6f track %.4g effort %.4g chatter %.4g sat %.4g crash %g\n", th, ee.cost, ee.terms.track, ee.terms.effort, ee.terms.chatter, ee.terms.saturation, ee.terms.crash);
  }
}

}  // namespace
}  // namespace quadtune
