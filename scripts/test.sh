#!/usr/bin/env bash
# The whole test suite on a fresh machine: installs the Debian packages, builds everything
# (Release, -Wall -Wextra) and runs every test with CTest; then the hardening steps of CI (README.md,
# "Hardening and fuzzing"): the suite again under ASan+UBSan (scripts/test-sanitize.sh) and a short,
# bounded libFuzzer run on every input loader (scripts/fuzz.sh).
#   scripts/test.sh [--no-hardening]     --no-hardening: the normal suite only
set -euo pipefail
cd "$(dirname "$0")/.."
hardening=1
if [ "${1:-}" = "--no-hardening" ]; then hardening=0; fi
bash scripts/setup.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$(nproc)"
ctest --test-dir build --output-on-failure -j"$(nproc)"
[ $hardening -eq 1 ] || exit 0
bash scripts/test-sanitize.sh
bash scripts/fuzz.sh 20
