#!/usr/bin/env bash
# The whole `quadtune simulate` process on the default problem (10 s at 1 kHz, figures off) against
# the flight itself (build/bench_tick SimulateFlight): median wall time of N runs (default 21).
#   scripts/bench_simulate.sh [runs]
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-21}
bash scripts/setup.sh
source scripts/build-env.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release "${QUADTUNE_LAUNCHER[@]}" > /dev/null
cmake --build build -j"$(nproc)" --target quadtune bench_tick
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
times=()
for i in $(seq "$runs"); do
  start=$(date +%s%N)
  ./build/quadtune simulate --problem problems/paper.json --no-figures --quiet --out "$out/run$i"
  times+=($(( $(date +%s%N) - start )))
  rm -rf "$out/run$i"
done
start=$(date +%s%N)
./build/quadtune --help > /dev/null
startup=$(( $(date +%s%N) - start ))
median=$(printf '%s\n' "${times[@]}" | sort -n | sed -n "$(( (runs + 1) / 2 ))p")
echo "simulate process (median of $runs): $(( median / 1000 )) us; start-up alone (--help): $(( startup / 1000 )) us"
./build/bench_tick --benchmark_filter='SimulateFlight' --benchmark_min_time=1
