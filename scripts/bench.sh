#!/usr/bin/env bash
# The benchmarks (figures quoted in README.md): builds and runs them.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build build -j"$(nproc)" --target bench_plant
./build/bench_plant "$@"
