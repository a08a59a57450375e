#!/usr/bin/env bash
# The whole test suite on a fresh machine: installs the Debian packages, builds everything
# (Release, -Wall -Wextra) and runs every test with CTest.
#   scripts/test.sh [--hardening]
# --hardening then runs the hardening steps (README.md, "Hardening and fuzzing"): the suite again
# under ASan+UBSan (scripts/test-sanitize.sh, build-sanitize/) and a bounded libFuzzer run of 20 s
# on every input loader (scripts/fuzz.sh, build-fuzz/). CI (.ci/run) does not pass it yet: the
# sanitized build has not yet been timed to completion on the CI machine (README.md gives the numbers).
set -euo pipefail
cd "$(dirname "$0")/.."
hardening=0
case "${1:-}" in
  "") ;;
  --hardening) hardening=1 ;;
  *) echo "usage: scripts/test.sh [--hardening]" >&2; exit 2 ;;
esac
bash scripts/setup.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$(nproc)"
ctest --test-dir build --output-on-failure -j"$(nproc)"
if [ $hardening -eq 1 ]; then
  bash scripts/test-sanitize.sh
  bash scripts/fuzz.sh 20
fi
