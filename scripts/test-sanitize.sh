#!/usr/bin/env bash
# The whole test suite under AddressSanitizer and UndefinedBehaviorSanitizer, in its own build
# directory (build-sanitize, RelWithDebInfo, -DQUADTUNE_SANITIZE=ON). Any sanitizer report fails the
# test that triggered it. Not yet part of scripts/test.sh (and so of CI): a full sanitized build
# on this 2-core machine has not yet been run to completion and measured.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cmake -S . -B build-sanitize -DCMAKE_BUILD_TYPE=RelWithDebInfo -DQUADTUNE_SANITIZE=ON -DQUADTUNE_BUILD_BENCHMARKS=OFF
cmake --build build-sanitize -j"$(nproc)"
export ASAN_OPTIONS=${ASAN_OPTIONS:-abort_on_error=0:detect_leaks=1}
export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
ctest --test-dir build-sanitize --output-on-failure -j"$(nproc)"
