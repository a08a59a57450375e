#!/usr/bin/env bash
# The whole test suite on a fresh machine: installs the Debian packages, builds everything
# (Release, -Wall -Wextra) and runs every test with CTest, then the whole suite again under
# AddressSanitizer and UndefinedBehaviorSanitizer in build-sanitize/ (scripts/test-sanitize.sh),
# then every input loader's libFuzzer harness on the same 20 000 inputs each (scripts/fuzz.sh --runs:
# seeded, so a clean clone fuzzes what this checkout was fuzzed with; build-fuzz/, clang-14).
#   scripts/test.sh [--quick | --hardening]
# --quick stops after the Release suite; --hardening adds a time-bounded libFuzzer run of 20 s on every
# loader from its growing corpus (new inputs each time). CI (.ci/run) runs it with no option.
set -euo pipefail
cd "$(dirname "$0")/.."
sanitize=1
fuzz=0
case "${1:-}" in
  "") ;;
  --quick) sanitize=0 ;;
  --hardening) fuzz=1 ;;
  *) echo "usage: scripts/test.sh [--quick | --hardening]" >&2; exit 2 ;;
esac
bash scripts/setup.sh
source scripts/build-env.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release "${QUADTUNE_LAUNCHER[@]}"
cmake --build build -j"$(nproc)"
ctest --test-dir build --output-on-failure -j"$(nproc)"
# Under the sanitizers all but three slow tests (README.md "Sanitizers": cli_tune and cli_interrupt
# tune over and over, schemas_shipped_files starts the loader 841 times; 6, 20 and 12 min
# there); `scripts/test-sanitize.sh` alone runs them too.
if [ $sanitize -eq 1 ]; then
  bash scripts/test-sanitize.sh -E '^(cli_tune|cli_interrupt|schemas_shipped_files)$'
  bash scripts/fuzz.sh --runs 20000
fi
if [ $fuzz -eq 1 ]; then bash scripts/fuzz.sh 20; fi
