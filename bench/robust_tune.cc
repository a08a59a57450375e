// Robust tuning on the default problem (issue 13's goal: 32 training scenarios tuned in under 60 s
// on 2 cores, to a cost no worse than with 2 scenarios on the held-out validation set). Tunes
// problems/paper.json with its own stages and seed on S training scenarios (common random numbers:
// the same S scenarios at every evaluation) for each S given, then evaluates each tuned theta with
// the same cost over the problem's validation scenarios (held out: their own name and seed).
// Usage: robust_tune [threads] [S...]        (default: 2 threads, S = 2 8 32)
#include <cstdio>
#include <string>
#include <vector>

#include "quadtune/io/problem_file.hpp"
#include "quadtune/tune/tuner.hpp"

using namespace quadtune;

int main(int argc, char** argv) {
  const TunableProblem tunable = load_tunable_problem(QUADTUNE_SOURCE_DIR "/problems/paper.json");
  const Problem& problem = tunable.problem;
  const int threads = argc > 1 ? std::stoi(argv[1]) : 2;
  std::vector<int> counts;
  for (int i = 2; i < argc; ++i) counts.push_back(std::stoi(argv[i]));
  if (counts.empty()) counts = {2, 8, 32};
  if (!problem.validation) {
    std::fprintf(stderr, "robust_tune: the problem has no validation section\n");
    return 2;
  }
  TuningSpec held_out = tunable.tuning;
  held_out.training_set.reset();
  held_out.training = problem.validation->scenario;
  held_out.training_count = problem.validation->count;
  const TuningCost validation(problem, held_out, threads);
  std::printf("problem %s, %d threads; held-out cost over %d validation scenarios\n", problem.name.c_str(), threads,
              validation.scenario_count());
  std::printf("%-10s %12s %8s %14s %14s\n", "scenarios", "tune wall s", "evals", "training cost", "held-out cost");
  for (int s : counts) {
    TuningSpec spec = tunable.tuning;
    spec.training_set.reset();
    spec.training_count = s;
    const TuningCost cost(problem, spec, threads);
    const TuningResult r = run_pipeline(cost, spec.stages, spec.seed, nullptr);
    const Evaluation v = validation.evaluate(r.best_theta, false);
    std::printf("%-10d %12.2f %8zu %14.6g %14.6g\n", s, r.wall_s, r.history.size(), r.best.cost, v.cost);
    std::fflush(stdout);
  }
  return 0;
}
