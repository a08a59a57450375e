#!/usr/bin/env bash
# The whole test suite under AddressSanitizer and UndefinedBehaviorSanitizer, in its own build
# directory (build-sanitize, RelWithDebInfo, -DQUADTUNE_SANITIZE=ON). Any sanitizer report fails the
# test that triggered it. Separate from scripts/test.sh because together they take longer than the
# 15 minutes a CI run is given on a 2-core machine (times measured in the README, "Tests").
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cmake -S . -B build-sanitize -DCMAKE_BUILD_TYPE=RelWithDebInfo -DQUADTUNE_SANITIZE=ON -DQUADTUNE_BUILD_BENCHMARKS=OFF
cmake --build build-sanitize -j"$(nproc)"
export ASAN_OPTIONS=${ASAN_OPTIONS:-abort_on_error=0:detect_leaks=1}
export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
ctest --test-dir build-sanitize --output-on-failure -j"$(nproc)"
