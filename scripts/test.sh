#!/usr/bin/env bash
# The whole test suite on a fresh machine: installs the Debian packages, builds everything
# (Release, -Wall -Wextra) and runs every test with CTest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$(nproc)"
ctest --test-dir build --output-on-failure -j"$(nproc)"
