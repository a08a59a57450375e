// The position-mode comparison of issue 8 (docs/comparison.md §2):
// flies gain sets on one problem's reference, on the nominal plant and under the problem's own
// scenario (its parameter errors, disturbances and sensors), and prints one Markdown table row per
// gain set with the position RMS error |p - p_d| after the first 2 s (the start-up transient).
// Usage: kUsage.
#include <cstdio>
#include <string>

#include "bench_args.hpp"
#include "quadtune/io/problem_file.hpp"
#include "quadtune/runtime/gain_set_file.hpp"
#include "quadtune/sim/simulation.hpp"

using namespace quadtune;

namespace {

constexpr double kSkipS = 2.0;

double rms_after_start(const Problem& problem, const GainSet& gains, const Scenario& scenario, bool& crashed) {
  const SimulationResult r = simulate_flight(problem, gains, scenario);
  crashed = crashed || r.metrics.crashed;
  return position_rms_error_after(r.record, kSkipS);
}

constexpr const char* kUsage = "usage: compare_se3 PROBLEM.json LABEL=GAINS.json [LABEL=GAINS.json ...]\n";

int run(int argc, char** argv) {
  if (argc < 3) throw bench::UsageError("a problem and at least one LABEL=GAINS.json");
  const Problem problem = load_problem(argv[1]);
  const Scenario nominal = Scenario::nominal();
  const Scenario own = Scenario::realise(problem.scenario);
  for (int i = 2; i < argc; ++i) {
    const std::string arg = argv[i];
    const std::size_t eq = arg.find('=');
    if (eq == std::string::npos) throw bench::UsageError(arg + ": expected LABEL=GAINS.json");
    const GainSet gains = load_gain_set(arg.substr(eq + 1));
    bool crashed = false;
    const double rms_nominal = rms_after_start(problem, gains, nominal, crashed);
    const double rms_own = rms_after_start(problem, gains, own, crashed);
    std::printf("| %s | %s | %.5f | %.5f |%s\n", problem.name.c_str(), arg.substr(0, eq).c_str(), rms_nominal,
                rms_own, crashed ? " crashed" : "");
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return bench::bench_main(argc, argv, kUsage, [&] { return run(argc, argv); });
}
