#!/usr/bin/env bash
# The main job on the shipped default problem, on a fresh machine: installs the Debian packages,
# builds quadtune and tunes the default problem (problems/paper.json), writing results/paper/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build build -j"$(nproc)" --target quadtune
./build/quadtune tune --problem problems/paper.json --force "$@"   # replaces results/paper/ whole
