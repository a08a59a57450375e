// Speed of the tuning cost on the default problem (problems/paper.json):
//   CostEvaluation/threads:N   one evaluation of J (all training scenarios), N threads
//   CostGradient/threads:N     one evaluation of J with its exact Jet gradient
// The gradient's cost as a multiple of a plain evaluation is the ratio of the two (compare it with
// the 2n + 1 evaluations of central differences, n = the number of searched gains).
#include <benchmark/benchmark.h>

#include "quadtune/io/problem_file.hpp"
#include "quadtune/tune/tuning_cost.hpp"

namespace quadtune {
namespace {

struct DefaultProblem {
  TunableProblem tunable = load_tunable_problem(QUADTUNE_SOURCE_DIR "/problems/paper.json");
  Problem& problem = tunable.problem;
  TuningSpec& spec = tunable.tuning;
};
const DefaultProblem& default_problem() {
  static const DefaultProblem p;
  return p;
}

void CostEvaluation(benchmark::State& state) {
  const DefaultProblem& d = default_problem();
  const TuningCost cost(d.problem, d.spec, static_cast<int>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(cost.evaluate(cost.start(), false).cost);
  state.counters["evaluations_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["gains"] = cost.dimension();
  state.counters["scenarios"] = cost.scenario_count();
}
BENCHMARK(CostEvaluation)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->UseRealTime();

void CostGradient(benchmark::State& state) {
  const DefaultProblem& d = default_problem();
  const TuningCost cost(d.problem, d.spec, static_cast<int>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(cost.evaluate(cost.start(), true).gradient.data());
  state.counters["gains"] = cost.dimension();
}
BENCHMARK(CostGradient)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace quadtune
