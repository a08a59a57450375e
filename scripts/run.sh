#!/usr/bin/env bash
# The main job on the shipped default problem, on a fresh machine: installs the Debian packages,
# builds quadtune and flies the default problem, writing its outputs under results/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build build -j"$(nproc)" --target quadtune
./build/quadtune simulate --problem problems/paper.json "$@"
