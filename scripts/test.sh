#!/usr/bin/env bash
# The whole test suite on a fresh machine (what CI runs: .ci/run). Phases, each timed:
#   setup            the Debian packages (scripts/setup.sh)
#   release build    everything, Release, -Wall -Wextra, in build/
#   release tests    every test, CTest -j2
#   sanitize build   one clang-14 build with AddressSanitizer, UndefinedBehaviorSanitizer and
#                    libFuzzer's coverage (build-sanitize/): the unit tests and the fuzz harnesses
#   sanitize tests   the GoogleTest unit tests under the sanitizers (scripts/test-sanitize.sh --ci)
#   fuzz             every input loader's harness for a fixed time each (scripts/fuzz.sh)
#   scripts/test.sh [--quick | --hardening]
# --quick stops after the Release suite; --hardening fuzzes each loader for 120 s instead of 15.
set -euo pipefail
cd "$(dirname "$0")/.."
mode=full
case "${1:-}" in
  "") ;;
  --quick) mode=quick ;;
  --hardening) mode=hardening ;;
  *) echo "usage: scripts/test.sh [--quick | --hardening]" >&2; exit 2 ;;
esac
phases=()
started=$(date +%s)
phase_start=$started
phase_done() {  # phase_done NAME: prints and records the time since the previous phase ended
  local now
  now=$(date +%s)
  phases+=("$(printf '%-16s %5d s' "$1" $((now - phase_start)))")
  echo "test.sh: phase '$1' took $((now - phase_start)) s" >&2
  phase_start=$now
}
summary() {
  printf 'test.sh: %s\n' "${phases[@]}" "$(printf '%-16s %5d s' total $(($(date +%s) - started)))" >&2
}
trap summary EXIT

bash scripts/setup.sh
phase_done setup
source scripts/build-env.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release "${QUADTUNE_LAUNCHER[@]}" > /dev/null
cmake --build build -j"$(nproc)"
phase_done "release build"
ctest --test-dir build --output-on-failure -j"$(nproc)"
phase_done "release tests"
[ $mode = quick ] && exit 0

bash scripts/test-sanitize.sh --build-only
phase_done "sanitize build"
bash scripts/test-sanitize.sh --ci
phase_done "sanitize tests"
if [ $mode = hardening ]; then bash scripts/fuzz.sh 120; else bash scripts/fuzz.sh 15; fi
phase_done fuzz
