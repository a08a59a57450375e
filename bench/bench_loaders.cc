// Speed of each input loader on a shipped file (the fuzz harnesses' throughput is bounded by it:
// docs/testing.md §3.2). Each benchmark loads the same file again and again, reading and checking
// every section as the commands do.
#include <benchmark/benchmark.h>

#include <string>

#include "quadtune/io/airframe_file.hpp"
#include "quadtune/io/csv.hpp"
#include "quadtune/io/disturbance_set.hpp"
#include "quadtune/io/problem_file.hpp"
#include "quadtune/io/reference_json.hpp"
#include "quadtune/io/requirements_file.hpp"
#include "quadtune/runtime/gain_set_file.hpp"

namespace quadtune {
namespace {

// Loads the shipped file `relative` with `load` again and again.
template <typename Load>
void LoadShipped(benchmark::State& state, Load load, const char* relative) {
  const std::string path = std::string(QUADTUNE_SOURCE_DIR) + "/" + relative;
  for (auto _ : state) benchmark::DoNotOptimize(load(path));
}

#define QUADTUNE_LOADER_BENCH(name, call, file) \
  BENCHMARK_CAPTURE(LoadShipped, name, [](const std::string& p) { return call; }, file) \
      ->Name(#name)                                                                        \
      ->Unit(benchmark::kMicrosecond)

QUADTUNE_LOADER_BENCH(LoadAirframe/x500, load_airframe(p), "problems/airframes/x500.json");
QUADTUNE_LOADER_BENCH(LoadProblem/paper, load_problem(p), "problems/paper.json");
QUADTUNE_LOADER_BENCH(LoadProblem/x500_figure_eight, load_problem(p), "problems/x500_figure_eight.json");
QUADTUNE_LOADER_BENCH(LoadGainSet/results_paper, load_gain_set(p), "results/paper/gains.json");
QUADTUNE_LOADER_BENCH(LoadDisturbanceSet/moderate, load_disturbance_set(p), "problems/disturbances/moderate.json");
QUADTUNE_LOADER_BENCH(LoadRequirements/paper_strict, load_requirements_file(p, FlightMode::attitude),
                      "problems/requirements/paper_strict.json");
QUADTUNE_LOADER_BENCH(LoadRotorCommandsCsv/x500_manoeuvre, load_rotor_commands_csv(p),
                      "problems/replays/x500_manoeuvre.csv");
QUADTUNE_LOADER_BENCH(LoadReferenceCsv/four_points, load_path_csv(p), "tests/fuzz/seeds/reference_csv/four_points.csv");

}  // namespace
}  // namespace quadtune
