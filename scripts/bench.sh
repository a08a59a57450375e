#!/usr/bin/env bash
# The benchmarks whose figures docs/performance.md §5 quotes: the plant and integrators, the tuning cost and its
# gradient, one closed-loop tick against a lean step, and the optimizer race on the default problem.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
source scripts/build-env.sh  # the compiler cache, as scripts/test.sh configures build/ (no rebuild between them)
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release "${QUADTUNE_LAUNCHER[@]}" > /dev/null
cmake --build build -j"$(nproc)" --target bench_plant bench_tune bench_tick optimizer_race
./build/bench_plant --benchmark_min_time=0.5
./build/bench_tune --benchmark_min_time=2
./build/bench_tick --benchmark_min_time=1 --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
./build/optimizer_race
