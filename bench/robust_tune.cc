// Robust tuning on the default problem (issue 13's goal: 32 training scenarios tuned in under 60 s
// on 2 cores, to a cost no worse than with 2 scenarios on the held-out validation set). Tunes a
// problem with its own stages and seed on S training scenarios (common random numbers: the same S
// scenarios at every evaluation) for each S given, then evaluates each tuned theta with the same
// cost over the problem's validation scenarios (held out: their own name and seed). Options: kUsage.
// Each tune after the first is also compared with the first on the held-out scenarios, scenario by
// scenario (common random numbers): the mean paired difference of their costs J_s and its standard
// error, both relative to the first tune's held-out cost. A difference within about two standard
// errors of 0 is not one the held-out set can tell apart.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

#include "bench_args.hpp"
#include "quadtune/io/problem_file.hpp"
#include "quadtune/sim/parallel_for.hpp"
#include "quadtune/tune/flight_cost.hpp"
#include "quadtune/tune/tuner.hpp"

using namespace quadtune;
using bench::parse_int;
using bench::UsageError;

namespace {

constexpr const char* kUsage =
    "usage: robust_tune [options] [threads] [S...]      (default: 2 threads, S = 2 8 32)\n"
    "  --problem=FILE          the problem (default problems/paper.json)\n"
    "  --line-search=L         every Ceres stage's line_search: cubic, quadratic or bisection (docs/cost.md §5.2)\n"
    "  --first-stage-on=K      the first stage on the first K training scenarios only, the later stages on\n"
    "                          all S from its best point\n"
    "  --warm-start=K          every stage on K, then the stages after the first on all S from there\n"
    "  --held-out=N            the first N validation samples instead of the problem's count\n"
    "  --shared-normalisers    tune with the held-out starting flights' normalisers (docs/cost.md §3.1)\n"
    "Options in this order, before the threads and counts.\n";

constexpr int kMaxScenarios = 100000;

int run(int argc, char** argv) {
  int first = 1;
  std::string problem_file = QUADTUNE_SOURCE_DIR "/problems/paper.json";
  if (argc > first && std::string(argv[first]).rfind("--problem=", 0) == 0) {
    problem_file = std::string(argv[first]).substr(10);
    ++first;
  }
  TunableProblem tunable = load_tunable_problem(problem_file);
  const Problem& problem = tunable.problem;
  if (argc > first && std::string(argv[first]).rfind("--line-search=", 0) == 0) {
    const std::string choice = std::string(argv[first]).substr(14);
    const CeresLineSearch line_search = choice == "cubic"       ? CeresLineSearch::cubic
                                        : choice == "quadratic" ? CeresLineSearch::quadratic
                                        : choice == "bisection" ? CeresLineSearch::bisection
                                                                : throw UsageError("--line-search: \"" + choice + "\" is none of cubic, quadratic, bisection");
    for (StageSpec& stage : tunable.tuning.stages)
      if (stage.kind == OptimizerKind::ceres) stage.line_search = line_search;
    ++first;
  }
  // Experiments: stage 1 (--first-stage-on) or every stage (--warm-start) on the first K training
  // scenarios, then the stages after the first on all S from that best point.
  int first_on = 0;
  bool warm_start = false;
  if (argc > first && std::string(argv[first]).rfind("--first-stage-on=", 0) == 0) {
    first_on = parse_int(std::string_view(argv[first]).substr(17), "--first-stage-on", 1, kMaxScenarios);
    ++first;
  } else if (argc > first && std::string(argv[first]).rfind("--warm-start=", 0) == 0) {
    first_on = parse_int(std::string_view(argv[first]).substr(13), "--warm-start", 1, kMaxScenarios);
    warm_start = true;
    ++first;
  }
  int held_out_count = 0;  // 0: the problem's validation count
  if (argc > first && std::string(argv[first]).rfind("--held-out=", 0) == 0) {
    held_out_count = parse_int(std::string_view(argv[first]).substr(11), "--held-out", 1, kMaxScenarios);
    ++first;
  }
  bool shared_normalisers = false;  // train on the held-out flights' normalisers (docs/cost.md §3.1)
  if (argc > first && std::string(argv[first]) == "--shared-normalisers") {
    shared_normalisers = true;
    ++first;
  }
  for (int i = first; i < argc; ++i)
    if (std::string_view(argv[i]).rfind("--", 0) == 0)
      throw UsageError(std::string(argv[i]) + ": not an option, or one out of order");
  const int threads = argc > first ? parse_int(argv[first], "threads", 1, 1024) : 2;
  std::vector<int> counts;
  for (int i = first + 1; i < argc; ++i) counts.push_back(parse_int(argv[i], "training scenarios", 1, kMaxScenarios));
  if (counts.empty()) counts = {2, 8, 32};
  if (!problem.validation) {
    std::fprintf(stderr, "robust_tune: the problem has no validation section\n");
    return 2;
  }
  TuningSpec held_out = tunable.tuning;
  held_out.training_set.reset();
  held_out.training = problem.validation->scenario;
  held_out.training_count = held_out_count > 0 ? held_out_count : problem.validation->count;
  const TuningCost validation(problem, held_out, threads);
  std::printf("problem %s, %d threads; held-out cost over %d validation scenarios\n", problem.name.c_str(), threads,
              validation.scenario_count());
  std::printf("%-10s %12s %8s %14s %14s\n", "scenarios", "tune wall s", "evals", "training cost", "held-out cost");
  // J_s of theta over each held-out scenario (the held-out cost is their mean), on `threads`.
  const auto held_out_costs = [&](const std::vector<double>& theta) {
    const ControllerGains<double> gains = validation.space().gains<double>(validation.context().base->gains, theta.data());
    std::vector<double> costs(validation.scenarios().size());
    parallel_for(static_cast<int>(costs.size()), threads, [&](int i) {
      const auto k = static_cast<std::size_t>(i);
      costs[k] = flight_cost<double>(validation.context(), validation.scenarios()[k], gains).terms.total();
    });
    return costs;
  };
  std::vector<double> first_costs;
  int first_count = 0;
  const auto compare_with_first = [&](int s, const std::vector<double>& theta) {
    const std::vector<double> costs = held_out_costs(theta);
    if (first_costs.empty()) {
      first_costs = costs;
      first_count = s;
      return;
    }
    if (costs.size() < 2) return;  // no standard error from one scenario
    const double n = static_cast<double>(costs.size());
    double first_mean = 0.0, mean = 0.0;
    for (std::size_t i = 0; i < costs.size(); ++i) {
      first_mean += first_costs[i] / n;
      mean += (costs[i] - first_costs[i]) / n;
    }
    double squares = 0.0;
    for (std::size_t i = 0; i < costs.size(); ++i) squares += std::pow(costs[i] - first_costs[i] - mean, 2);
    const double standard_error = std::sqrt(squares / (n - 1.0) / n);
    std::printf("           held-out, paired with the %d-scenario tune (%.6g) over %zu scenarios: %+.3f %% (standard error %.3f %%)\n",
                first_count, first_mean, costs.size(), 100.0 * mean / first_mean, 100.0 * standard_error / first_mean);
    std::fflush(stdout);
  };
  for (int s : counts) {
    TuningSpec spec = tunable.tuning;
    spec.training_set.reset();
    spec.training_count = s;
    if (shared_normalisers) spec.normalisers = validation.context().normalisers;
    const TuningCost cost(problem, spec, threads);
    if (first_on > 0) {
      const auto t0 = std::chrono::steady_clock::now();
      TuningSpec few = spec;
      few.training_count = first_on;
      const TuningCost cost_few(problem, few, threads);
      const TuningResult r1 = warm_start ? run_pipeline(cost_few, spec.stages, spec.seed, nullptr)
                                         : run_pipeline(cost_few, {spec.stages[0]}, spec.seed, nullptr);
      TuningRun run(cost, nullptr);
      StageSpec start_stage;
      start_stage.algorithm = "start";
      run.begin_stage(0, start_stage);
      const double handed_over = run.evaluate(r1.best_theta, false).cost;
      for (std::size_t i = 1; i < spec.stages.size(); ++i) {
        run.begin_stage(static_cast<int>(i) + 1, spec.stages[i]);
        if (spec.stages[i].kind == OptimizerKind::nlopt)
          run_nlopt_stage(run, spec.stages[i], spec.seed + i);
        else
          run_ceres_stage(run, spec.stages[i]);
      }
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const Evaluation v = validation.evaluate(run.best_theta(), false);
      std::printf("%-10d %12.2f %8zu %14.6g %14.6g  (%s on %d: %zu evals, %.2f s, handing over at %.6g)\n", s,
                  wall, r1.history.size() + run.history().size(), run.best().cost, v.cost,
                  warm_start ? "every stage" : "stage 1", first_on, r1.history.size(), r1.wall_s, handed_over);
      std::fflush(stdout);
      compare_with_first(s, run.best_theta());
      continue;
    }
    const TuningResult r = run_pipeline(cost, spec.stages, spec.seed, nullptr);
    const Evaluation v = validation.evaluate(r.best_theta, false);
    std::printf("%-10d %12.2f %8zu %14.6g %14.6g\n", s, r.wall_s, r.history.size(), r.best.cost, v.cost);
    std::fflush(stdout);
    compare_with_first(s, r.best_theta);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return bench::bench_main(argc, argv, kUsage, [&] { return run(argc, argv); });
}
