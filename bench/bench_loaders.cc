// Speed of each input loader on a shipped file (the fuzz harnesses' throughput is bounded by it:
// README.md, "Fuzzing"). Each benchmark loads the same file again and again, reading and checking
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

std::string shipped(const char* relative) { return std::string(QUADTUNE_SOURCE_DIR) + "/" + relative; }

void Airframe_(benchmark::State& state) {
  const std::string path = shipped("problems/airframes/x500.json");
  for (auto _ : state) benchmark::DoNotOptimize(load_airframe(path));
}
BENCHMARK(Airframe_)->Name("LoadAirframe/x500")->Unit(benchmark::kMicrosecond);

void Problem_(benchmark::State& state, const char* file) {
  const std::string path = shipped(file);
  for (auto _ : state) benchmark::DoNotOptimize(load_problem(path));
}
BENCHMARK_CAPTURE(Problem_, paper, "problems/paper.json")->Name("LoadProblem/paper")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(Problem_, figure_eight, "problems/x500_figure_eight.json")
    ->Name("LoadProblem/x500_figure_eight")->Unit(benchmark::kMicrosecond);

void GainSet_(benchmark::State& state) {
  const std::string path = shipped("results/paper/gains.json");
  for (auto _ : state) benchmark::DoNotOptimize(load_gain_set(path));
}
BENCHMARK(GainSet_)->Name("LoadGainSet/results_paper")->Unit(benchmark::kMicrosecond);

void DisturbanceSet_(benchmark::State& state) {
  const std::string path = shipped("problems/disturbances/moderate.json");
  for (auto _ : state) benchmark::DoNotOptimize(load_disturbance_set(path));
}
BENCHMARK(DisturbanceSet_)->Name("LoadDisturbanceSet/moderate")->Unit(benchmark::kMicrosecond);

void Requirements_(benchmark::State& state) {
  const std::string path = shipped("problems/requirements/paper_strict.json");
  for (auto _ : state) benchmark::DoNotOptimize(load_requirements_file(path, FlightMode::attitude));
}
BENCHMARK(Requirements_)->Name("LoadRequirements/paper_strict")->Unit(benchmark::kMicrosecond);

void RotorCommands_(benchmark::State& state) {
  const std::string path = shipped("problems/replays/x500_manoeuvre.csv");
  for (auto _ : state) benchmark::DoNotOptimize(load_rotor_commands_csv(path));
}
BENCHMARK(RotorCommands_)->Name("LoadRotorCommandsCsv/x500_manoeuvre")->Unit(benchmark::kMicrosecond);

void ReferenceCsv_(benchmark::State& state) {
  const std::string path = shipped("tests/fuzz/seeds/reference_csv/four_points.csv");
  for (auto _ : state) benchmark::DoNotOptimize(load_path_csv(path));
}
BENCHMARK(ReferenceCsv_)->Name("LoadReferenceCsv/four_points")->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace quadtune
