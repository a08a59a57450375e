#!/usr/bin/env bash
# The test suite under AddressSanitizer and UndefinedBehaviorSanitizer (README.md, "Hardening"), in
# its own build directory (build-sanitize: RelWithDebInfo, -DQUADTUNE_SANITIZE=ON, no benchmarks).
# Any sanitizer report fails the test that triggered it: UBSan is built with
# -fno-sanitize-recover=all, ASan stops at its first report, LeakSanitizer checks every process at
# exit (the tests that start mpirun turn it off: tests/CMakeLists.txt). Extra arguments go to ctest,
# e.g. `scripts/test-sanitize.sh -E '^cli_tune$'` (scripts/test.sh, as CI runs it, leaves out its three
# slowest tests so).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
source scripts/build-env.sh
cmake -S . -B build-sanitize -DCMAKE_BUILD_TYPE=RelWithDebInfo -DQUADTUNE_SANITIZE=ON -DQUADTUNE_BUILD_BENCHMARKS=OFF \
  "${QUADTUNE_LAUNCHER[@]}"
start=$(date +%s)
cmake --build build-sanitize -j"$(nproc)"
built=$(date +%s)
export ASAN_OPTIONS=${ASAN_OPTIONS:-abort_on_error=0:detect_leaks=1}
export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
ctest --test-dir build-sanitize --output-on-failure -j"$(nproc)" "$@"
echo "test-sanitize: build $((built - start)) s, tests $(($(date +%s) - built)) s"
