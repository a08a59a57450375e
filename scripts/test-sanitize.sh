#!/usr/bin/env bash
# The test suite under AddressSanitizer and UndefinedBehaviorSanitizer (docs/testing.md §3.1), in
# one clang-14 build that also holds the fuzz harnesses (build-sanitize: RelWithDebInfo,
# -DQUADTUNE_FUZZ=ON, which implies -DQUADTUNE_SANITIZE=ON; no benchmarks; scripts/fuzz.sh uses it).
# Any sanitizer report fails the test that triggered it: UBSan is built with
# -fno-sanitize-recover=all, ASan stops at its first report, LeakSanitizer checks every process at
# exit (the tests that start mpirun turn it off: tests/CMakeLists.txt).
#   scripts/test-sanitize.sh [--build-only | --ci] [ctest arguments...]
# --build-only builds and stops; --ci runs the GoogleTest unit tests alone: the command-line, schema,
# deployment and architecture scripts (minutes each under the sanitizers: they tune again and again,
# or start the loader hundreds of times) run in the Release suite, as does the optimum scan below;
# extra arguments go to ctest,
# e.g. -R '^Csv'.
set -euo pipefail
cd "$(dirname "$0")/.."
build_only=0
ci=0
case "${1:-}" in
  --build-only) build_only=1; shift ;;
  --ci) ci=1; shift ;;
esac
bash scripts/setup.sh
source scripts/build-env.sh
cmake -S . -B build-sanitize -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++-14 -DQUADTUNE_FUZZ=ON \
  -DQUADTUNE_BUILD_BENCHMARKS=OFF "${QUADTUNE_LAUNCHER[@]}" > /dev/null
cmake --build build-sanitize -j"$(nproc)"
[ $build_only -eq 1 ] && exit 0
export ASAN_OPTIONS=${ASAN_OPTIONS:-abort_on_error=0:detect_leaks=1}
export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
slow=()
# The scan of one gain's optimum (Tuner.OptimizersFind...) flies about a thousand flights to check the
# optimizers' accuracy, 78 s instrumented; the other Tuner tests run the NLopt algorithms and the
# Jet Ceres stage instrumented (the numeric-Jacobian Ceres stage then runs in the Release suite only).
[ $ci -eq 1 ] && slow=(-E '^(cli_|schema|deploy_|architecture_|Tuner\.OptimizersFindTheScannedOptimumOfOneGain$)')
ctest --test-dir build-sanitize --output-on-failure -j"$(nproc)" "${slow[@]}" "$@"
