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
#include "quadtune/sim/rk4.hpp"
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


void fd_explore(SwitchingFunction sw, double smoothing, double dead_zone_scale) {
  json j = paper_json();
  j["flight"]["duration_s"] = 2.0;
  j["tuning"]["training_scenarios"]["count"] = 1;
  j["tuning"]["search_space"] = {gain("beta", {"z"}, 0.5, 20, true), gain("beta", {"roll", "pitch"}, 1, 50, true),
                                 gain("Gamma", {"z", "roll", "pitch", "yaw"}, 1, 1000, true),
                                 gain("boundary_layer", {"z"}, 0.005, 0.5, true)};
  Problem problem = load_problem(write_problem(j, "explore"));
  problem.gain_set.structure.switching = sw;
  problem.gain_set.structure.power_smoothing = smoothing;
  for (auto& k : problem.gain_set.gains.channel) k(nntsmc_gain::dead_zone) *= dead_zone_scale;
  const TuningSpec spec = read_tuning_spec(problem);
  const TuningCost cost(problem, spec, 1);
  const std::vector<std::vector<double>> points = {{0.3, 0.6, 0.5, 0.4}, {0.7, 0.35, 0.25, 0.65}, {0.5, 0.8, 0.7, 0.2}};
  for (const auto& x : points) {
    const Evaluation g = cost.evaluate(x, true);
    double gn = 0; for (double v : g.gradient) gn += v * v; gn = std::sqrt(gn);
    std::printf("sw %d eps %g dz %g cost %.6f sat %g\n", (int)sw, smoothing, dead_zone_scale, g.cost, g.terms.saturation);
    for (double h : {1e-4, 1e-5, 1e-6, 1e-7}) {
      std::printf("  h %g:", h);
      for (int i = 0; i < 4; ++i) {
        auto xp = x, xm = x; xp[i] += h; xm[i] -= h;
        const double fd = (cost.evaluate(xp, false).cost - cost.evaluate(xm, false).cost) / (2 * h);
        std::printf(" [%.6g vs %.6g rel %.2e]", g.gradient[i], fd, std::abs(fd - g.gradient[i]) / std::max(std::abs(g.gradient[i]), 1e-3 * gn));
      }
      std::printf("\n");
    }
  }
}

TEST(Explore, Fd) {
  fd_explore(SwitchingFunction::tanh, 1e-3, 1.0);
  fd_explore(SwitchingFunction::tanh, 1e-3, 0.0);
  fd_explore(SwitchingFunction::sat, 0.0, 1.0);
}


void scan_explore(const json& g, bool disturbed, SwitchingFunction sw, double smoothing, double duration) {
  json j = paper_json();
  j["flight"]["duration_s"] = duration;
  j["reference"]["channels"] = {{"z", sine(1.0)}, {"roll", hold()}, {"pitch", hold()}, {"yaw", hold()}};
  j["tuning"]["training_scenarios"]["count"] = 1;
  if (!disturbed) {
    j["tuning"]["training_scenarios"]["scenario"]["disturbances"] = json::array();
    j["tuning"]["training_scenarios"]["scenario"]["mass_error"] = 0.0;
    j["tuning"]["training_scenarios"]["scenario"]["inertia_error"] = 0.0;
  }
  j["tuning"]["search_space"] = {g};
  Problem problem = load_problem(write_problem(j, "explore"));
  problem.gain_set.structure.switching = sw;
  problem.gain_set.structure.power_smoothing = smoothing;
  const TuningSpec spec = read_tuning_spec(problem);
  const TuningCost cost(problem, spec, 1);
  const int n = 200;
  std::vector<double> c(n + 1);
  for (int i = 0; i <= n; ++i) c[i] = cost.evaluate({double(i) / n}, false).cost;
  int minima = 0, best = 0;
  for (int i = 0; i <= n; ++i) {
    if (c[i] < c[best]) best = i;
    const bool left = i == 0 || c[i] < c[i - 1], right = i == n || c[i] < c[i + 1];
    if (left && right) { ++minima; std::printf("   local min at %.3f cost %.8f\n", double(i) / n, c[i]); }
  }
  std::printf("%s dist %d sw %d eps %g T %g: start %.3f minima %d best %.3f cost %.6f | c(0) %.4f c(.25) %.4f c(.5) %.4f c(.75) %.4f c(1) %.4f\n", g.dump().c_str(), disturbed, (int)sw, smoothing, duration,
              cost.start()[0], minima, double(best) / n, c[best], c[0], c[50], c[100], c[150], c[200]);
}

StageSpec nlopt_stage(const std::string& algorithm, long evaluations, double ftol, double xtol) {
  StageSpec s;
  s.kind = OptimizerKind::nlopt;
  s.algorithm = algorithm;
  s.max_evaluations = evaluations;
  s.ftol_rel = ftol;
  s.xtol_rel = xtol;
  s.max_time_s = 60.0;
  return s;
}
StageSpec ceres_stage(CeresJacobian jacobian, int iterations) {
  StageSpec s;
  s.kind = OptimizerKind::ceres;
  s.method = CeresMethod::levenberg_marquardt;
  s.jacobian = jacobian;
  s.max_iterations = iterations;
  s.function_tolerance = 1e-12;
  s.max_time_s = 60.0;
  return s;
}

void optimum_explore(bool d, SwitchingFunction sw, double smoothing) {
  json j = paper_json();
  j["flight"]["duration_s"] = 3.0;
  j["reference"]["channels"] = {{"z", sine(1.0)}, {"roll", hold()}, {"pitch", hold()}, {"yaw", hold()}};
  j["tuning"]["training_scenarios"]["count"] = 1;
  if (!d) {
    j["tuning"]["training_scenarios"]["scenario"]["disturbances"] = json::array();
    j["tuning"]["training_scenarios"]["scenario"]["mass_error"] = 0.0;
    j["tuning"]["training_scenarios"]["scenario"]["inertia_error"] = 0.0;
  }
  j["tuning"]["search_space"] = {gain("beta", {"z"}, 1, 200, true)};
  Problem problem = load_problem(write_problem(j, "explore"));
  problem.gain_set.structure.switching = sw;
  problem.gain_set.structure.power_smoothing = smoothing;
  const TuningSpec spec = read_tuning_spec(problem);
  const TuningCost cost(problem, spec, 1);
  auto f = [&](double t) { return cost.evaluate({t}, false).cost; };
  // fine scan
  int minima = 0; double prev2 = f(0.54), prev = f(0.54 + 1e-4);
  double best = 1e300, bt = 0;
  for (int i = 2; i <= 800; ++i) { double t = 0.54 + i * 1e-4; double c = f(t); if (prev < prev2 && prev < c) { ++minima; } if (c < best) { best = c; bt = t; } prev2 = prev; prev = c; }
  std::printf("dist %d sw %d fine-scan minima %d best %.5f cost %.10f\n", d, (int)sw, minima, bt, best);
  // golden section
  double lo = bt - 2e-4, hi = bt + 2e-4;
  const double r = (std::sqrt(5.0) - 1) / 2;
  double x1 = hi - r * (hi - lo), x2 = lo + r * (hi - lo), f1 = f(x1), f2 = f(x2);
  while (hi - lo > 1e-9) { if (f1 < f2) { hi = x2; x2 = x1; f2 = f1; x1 = hi - r * (hi - lo); f1 = f(x1); } else { lo = x1; x1 = x2; f1 = f2; x2 = lo + r * (hi - lo); f2 = f(x2); } }
  const double ts = 0.5 * (lo + hi), cs = f(ts);
  std::printf("  golden %.8f cost %.12f\n", ts, cs);
  for (const StageSpec& st : {nlopt_stage("LN_BOBYQA", 200, 1e-12, 1e-8), nlopt_stage("GN_DIRECT_L", 200, 1e-12, 1e-8), nlopt_stage("GN_CRS2_LM", 200, 1e-12, 1e-8),
                              ceres_stage(CeresJacobian::jet, 50), ceres_stage(CeresJacobian::numeric, 50)}) {
    auto t0 = std::chrono::steady_clock::now();
    const TuningResult res = run_pipeline(cost, {st}, 7, nullptr);
    std::printf("  %-40s theta %.8f (d %.2e) cost %.12f (rel %.2e) evals %zu %s %.2fs\n", st.describe().c_str(), res.best_theta[0], res.best_theta[0] - ts, res.best.cost, (res.best.cost - cs) / cs, res.history.size(), res.stages[0].stop_reason.c_str(), seconds_since(t0));
  }
}

void crash_explore(const json& g, SwitchingFunction sw, double smoothing) {
  json j = paper_json();
  j["flight"]["duration_s"] = 2.0;
  j["tuning"]["training_scenarios"]["count"] = 1;
  j["tuning"]["search_space"] = {g};
  Problem problem = load_problem(write_problem(j, "explore"));
  problem.gain_set.structure.switching = sw;
  problem.gain_set.structure.power_smoothing = smoothing;
  const TuningSpec spec = read_tuning_spec(problem);
  const TuningCost cost(problem, spec, 1);
  for (double t : {0.0, 0.5, 0.9, 1.0}) {
    const Evaluation e = cost.evaluate({t}, false), ej = cost.evaluate({t}, true);
    const auto r = cost.all_residuals(std::vector<double>{t}.data(), nullptr);
    std::printf("%s sw %d t %.2f: cost %.6g (jet %.6g) crashed %d/%d at %.4f crash %g grad %g\n", g.dump().c_str(), (int)sw, t, e.cost, ej.cost, e.crashed, ej.crashed, r[0].crash_time_s, e.terms.crash, ej.gradient[0]);
  }
}

TEST(Explore, GammaCrash) {
  json j = paper_json();
  j["flight"]["duration_s"] = 2.0;
  j["tuning"]["training_scenarios"]["count"] = 1;
  j["tuning"]["search_space"] = {gain("Gamma", {"z", "roll", "pitch", "yaw"}, 1, 1999, true)};
  Problem problem = load_problem(write_problem(j, "explore"));
  const TuningSpec spec = read_tuning_spec(problem);
  const TuningCost cost(problem, spec, 1);
  for (double t : {0.99, 0.999, 1.0}) {
    { const Evaluation e = cost.evaluate({t}, false); const auto r = cost.all_residuals(&t, nullptr);
      std::printf("evaluate: cost %.17g crashed %d terms %g %g %g %g %g; residual crashed %d time %g\n", e.cost, e.crashed, e.terms.track, e.terms.effort, e.terms.chatter, e.terms.saturation, e.terms.crash, r[0].crashed, r[0].crash_time_s); }
    const ControllerGains<double> g = spec.space.gains<double>(problem.gain_set.gains, &t);
    const Scenario& sc = cost.scenarios()[0];
    const PlantModel plant = sc.true_plant(PlantModel::from_airframe(problem.airframe));
    ClosedLoopSetup setup{&plant, &sc, problem.reference.get(), problem.gain_set.mode, problem.timing, problem.limits};
    QuadrotorController<double> controller(problem.gain_set, g);
    long last = -1;
    const FlightOutcome o = fly_closed_loop<double>(setup, controller, initial_state(setup),
      [&](PlantState<double>& x, const PlantInput<double>& u, double, double h) { rk4_advance(plant, x, u, h, 1); },
      [&](const Tick<double>& tick) { if (tick.k < 3 || tick.k % 200 == 0) std::printf("   k %ld c_hat z %g roll %g u %g %g cmd %g fault %d\n", tick.k, tick.telemetry.channel[0].c_hat, tick.telemetry.channel[1].c_hat, tick.telemetry.channel[0].u, tick.telemetry.channel[1].u, tick.telemetry.rotor_speed_cmd_radps(0), tick.telemetry.input_fault); last = tick.k; });
    std::printf("Gamma %g: crashed %d at %g (%s) ticks %ld last %ld; flight_cost crash_time %g\n", g.channel[0](nntsmc_gain::Gamma), o.crashed, o.crash_time_s, o.crash_reason.c_str(), o.ticks, last, cost.all_residuals(&t, nullptr)[0].crash_time_s);
  }
}

TEST(Explore, Crash) {
  crash_explore(gain("beta", {"z"}, 1, 1e4, true), SwitchingFunction::sat, 0.0);
  crash_explore(gain("beta", {"roll", "pitch"}, 1, 1e4, true), SwitchingFunction::sat, 0.0);
  crash_explore(gain("beta", {"roll", "pitch"}, 1, 1e4, true), SwitchingFunction::tanh, 1e-3);
  crash_explore(gain("Gamma", {"z", "roll", "pitch", "yaw"}, 1, 1999, true), SwitchingFunction::sat, 0.0);
  crash_explore(gain("boundary_layer", {"roll", "pitch"}, 1e-6, 0.1, true), SwitchingFunction::sat, 0.0);
  crash_explore(gain("lambda", {"z", "roll", "pitch", "yaw"}, 1e-5, 0.1, true), SwitchingFunction::sat, 0.0);
  crash_explore(gain("exponent", {"z", "roll", "pitch", "yaw"}, 0.5000001, 0.9, false), SwitchingFunction::sat, 0.0);
}

}  // namespace
}  // namespace quadtune
