#!/usr/bin/env bash
# The main job on the shipped default problem, on a fresh machine: installs the Debian packages,
# builds quadtune and tunes the default problem (problems/paper.json), writing results/paper/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
source scripts/build-env.sh  # the compiler cache, as scripts/test.sh configures build/ (no rebuild between them)
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release "${QUADTUNE_LAUNCHER[@]}" > /dev/null
cmake --build build -j"$(nproc)" --target quadtune
./build/quadtune tune --problem problems/paper.json --force "$@"   # replaces results/paper/ whole
