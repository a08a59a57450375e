// Speed of the tuning cost on the default problem (problems/paper.json):
//   CostEvaluation/threads:N   one evaluation of J (all training scenarios), N threads
//   CostGradient/threads:N     one evaluation of J with its exact Jet gradient
//   GradientAtGains/gains:n   the exact Jet gradient of both scenarios at n untied gains, 1 thread
// The gradient's cost as a multiple of a plain evaluation is the ratio of the two (compare it with
// the 2n + 1 evaluations of central differences, n = the number of searched gains).
#include <benchmark/benchmark.h>

#include "quadtune/io/problem_file.hpp"
#include "quadtune/tune/jet_cost.hpp"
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

// The default problem with n untied gains searched (20 gains x 4 channels at most), each in
// [value / 2, 2 value] on a log scale: the gradient's cost as the number of gains grows.
TuningSpec spec_with_gains(const DefaultProblem& d, int n) {
  static const int kinds[] = {nntsmc_gain::beta, nntsmc_gain::Gamma, nntsmc_gain::sigma, nntsmc_gain::rho,
                              nntsmc_gain::lambda, nntsmc_gain::boundary_layer, nntsmc_gain::L0, nntsmc_gain::kappa,
                              nntsmc_gain::Delta, nntsmc_gain::rbf_width, nntsmc_gain::rbf_scale_x,
                              nntsmc_gain::rbf_scale_v, nntsmc_gain::exponent, nntsmc_gain::dead_zone,
                              nntsmc_gain::L_min, nntsmc_gain::L_max, nntsmc_gain::c_min, nntsmc_gain::c_max,
                              nntsmc_gain::w_max, nntsmc_gain::error_floor};
  static const char* names[] = {"beta", "Gamma", "sigma", "rho", "lambda", "boundary_layer", "L0", "kappa", "Delta",
                                "rbf_width", "rbf_scale_x", "rbf_scale_v", "exponent", "dead_zone", "L_min", "L_max",
                                "c_min", "c_max", "w_max", "error_floor"};
  static const char* channels[] = {"z", "roll", "pitch", "yaw"};
  TuningSpec spec = d.spec;
  spec.space.parameters.clear();
  for (int j = 0; j < n; ++j) {
    SearchParameter p;
    const int kind = j / 4, c = j % 4;
    p.gain = names[kind];
    p.channels = {channels[c]};
    p.gain_index = kinds[kind];
    p.channel_indices = {c};
    const double v = d.problem.gain_set.gains.channel[static_cast<std::size_t>(c)](kinds[kind]);
    p.lo = v / 2.0;
    p.hi = v * 2.0;
    p.log_scale = true;
    spec.space.parameters.push_back(p);
  }
  return spec;
}

// One evaluation of J's residuals with their exact Jacobian at n gains, 1 thread: one Jet flight
// per scenario and per 16 gains (tune/jet_cost.hpp).
void GradientAtGains(benchmark::State& state) {
  const DefaultProblem& d = default_problem();
  const TuningSpec spec = spec_with_gains(d, static_cast<int>(state.range(0)));
  const TuningCost cost(d.problem, spec, 1);
  std::vector<double> derivative;
  std::vector<double> theta = cost.start();
  for (auto _ : state) {
    for (int s = 0; s < cost.scenario_count(); ++s)
      flight_cost_with_jacobian(cost.context(), cost.scenarios()[static_cast<std::size_t>(s)], cost.space(),
                                theta.data(), derivative);
  }
  state.counters["gains"] = cost.dimension();
}
BENCHMARK(GradientAtGains)
    ->Arg(12)->Arg(16)->Arg(20)->Arg(24)->Arg(28)->Arg(32)->Arg(36)->Arg(40)->Arg(44)->Arg(48)->Arg(56)->Arg(60)->Arg(64)->Arg(80)
    ->ArgName("gains")->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace quadtune
