#!/usr/bin/env bash
# The validation benchmark docs/performance.md §5 quotes: 1000 scenarios of the default problem (problems/paper.json,
# 10 s flights at 1 kHz, tuned gains) from problems/disturbances/moderate.json, on 1 and 2 threads
# and on 2 MPI ranks of 1 thread; prints wall times and the parallel efficiency T1 / (n Tn).
# Every run must write the same bytes (checked with cmp). usage: scripts/bench_validate.sh [count]
set -euo pipefail
cd "$(dirname "$0")/.."
count=${1:-1000}
bash scripts/setup.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build build -j"$(nproc)" --target quadtune
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
args=(validate --problem problems/paper.json --gains results/paper/gains.json
      --set problems/disturbances/moderate.json --count "$count" --no-figures --quiet)
# Wall seconds of a command (exit 1, a failed requirement, is a verdict, not an error).
seconds() { local s; s=$(date +%s.%N); "$@" || [ $? -eq 1 ]; python3 -c "print($(date +%s.%N) - $s)"; }
t1=$(seconds ./build/quadtune "${args[@]}" --threads 1 --out "$work/t1")
t2=$(seconds ./build/quadtune "${args[@]}" --threads 2 --out "$work/t2")
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
tm=$(seconds mpirun -n 2 ./build/quadtune "${args[@]}" --threads 1 --out "$work/mpi")
for f in validation.json scenarios.json scenarios.csv; do
  cmp "$work/t1/$f" "$work/t2/$f" && cmp "$work/t1/$f" "$work/mpi/$f"
done
python3 -c "print(f'$count scenarios: 1 thread {$t1:.2f} s, 2 threads {$t2:.2f} s (efficiency {100*$t1/(2*$t2):.0f} %), '
               f'2 MPI ranks of 1 thread {$tm:.2f} s (efficiency {100*$t1/(2*$tm):.0f} %)')"
