// How many evaluations and how much wall time each optimizer needs to come within 1 % of the best
// cost found on the default problem (problems/paper.json), all starting from its starting gains:
//   nlopt GN_CRS2_LM (global), nlopt LN_BOBYQA (local), nlopt LD_LBFGS (exact gradient),
//   ceres levenberg_marquardt with Jet Jacobians, and the shipped pipeline (CRS2, then Ceres).
// Usage: kUsage.
#include <cstdio>
#include <string>

#include "bench_args.hpp"
#include "quadtune/io/problem_file.hpp"
#include "quadtune/tune/tuner.hpp"

using namespace quadtune;

namespace {

constexpr const char* kUsage =
    "usage: optimizer_race [PROBLEM.json] [threads]   (default: problems/paper.json, the problem's threads)\n";

int run(int argc, char** argv) {
  if (argc > 3) throw bench::UsageError("at most two arguments");
  const std::string path = argc > 1 ? argv[1] : QUADTUNE_SOURCE_DIR "/problems/paper.json";
  TunableProblem tunable = load_tunable_problem(path);
  const Problem& problem = tunable.problem;
  const TuningSpec& spec = tunable.tuning;
  const int threads = argc > 2 ? bench::parse_int(argv[2], "threads", 1, 1024) : spec.threads;
  const TuningCost cost(problem, spec, threads);

  auto nlopt = [](const char* algorithm, long evaluations) {
    StageSpec s;
    s.kind = OptimizerKind::nlopt;
    s.algorithm = algorithm;
    s.max_evaluations = evaluations;
    s.ftol_rel = 1e-8;
    s.xtol_rel = 1e-8;
    s.max_time_s = 600.0;
    return s;
  };
  StageSpec ceres;
  ceres.kind = OptimizerKind::ceres;
  ceres.max_iterations = 25;
  ceres.function_tolerance = 1e-10;
  ceres.max_time_s = 600.0;
  struct Race {
    const char* name;
    std::vector<StageSpec> stages;
  };
  const std::vector<Race> races = {{"nlopt GN_CRS2_LM", {nlopt("GN_CRS2_LM", 800)}},
                                   {"nlopt LN_BOBYQA", {nlopt("LN_BOBYQA", 400)}},
                                   {"nlopt LD_LBFGS (jet gradient)", {nlopt("LD_LBFGS", 100)}},
                                   {"ceres LM (jet jacobian)", {ceres}},
                                   {"shipped pipeline", spec.stages}};
  std::vector<TuningResult> results;
  double best = 1e300;
  for (const Race& r : races) {
    results.push_back(run_pipeline(cost, r.stages, spec.seed, nullptr));
    best = std::min(best, results.back().best.cost);
    std::fprintf(stderr, "%s: best %.6g after %zu evaluations, %.1f s\n", r.name, results.back().best.cost,
                 results.back().history.size(), results.back().wall_s);
  }
  std::printf("problem %s, %d gains, %d scenarios, %d threads; best cost found %.6g (start %.6g)\n", problem.name.c_str(),
              cost.dimension(), cost.scenario_count(), threads, best, results[0].start.cost);
  std::printf("%-32s %12s %14s %12s %10s\n", "optimizer", "best cost", "evals to 1%", "time to 1%", "total s");
  for (std::size_t i = 0; i < races.size(); ++i) {
    long evals = -1;
    double wall = -1.0;
    for (const HistoryRow& row : results[i].history)
      if (row.cost <= 1.01 * best) {
        evals = row.evaluation;
        wall = row.wall_s;
        break;
      }
    if (evals > 0)
      std::printf("%-32s %12.6g %14ld %11.1fs %10.1f\n", races[i].name, results[i].best.cost, evals, wall, results[i].wall_s);
    else
      std::printf("%-32s %12.6g %14s %12s %10.1f\n", races[i].name, results[i].best.cost, "never", "-", results[i].wall_s);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return bench::bench_main(argc, argv, kUsage, [&] { return run(argc, argv); });
}
