#!/usr/bin/env bash
# The distributed-tuning benchmark docs/performance.md §5 quotes: the default problem (problems/paper.json) with
# 8 training scenarios and a fixed budget (--max-evaluations 20 per NLopt stage, the Ceres stage's
# iterations), on 1 process of 1 thread, 1 process of 2 threads and 2 MPI ranks of 1 thread; prints
# wall times and the parallel efficiency T1 / (n Tn). The tuned gains and the history (without its
# wall-time column) must be the same bytes in every run (checked).  usage: scripts/bench_tune_mpi.sh [scenarios]
set -euo pipefail
cd "$(dirname "$0")/.."
count=${1:-8}
bash scripts/setup.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build build -j"$(nproc)" --target quadtune
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
python3 - problems/paper.json "$work/problem.json" "$count" <<'PY'
import json, os, sys
source, target, count = sys.argv[1], sys.argv[2], int(sys.argv[3])
p = json.load(open(source))
for key in ("airframe", "gain_set"):
    p[key] = os.path.join(os.path.dirname(os.path.abspath(source)), p[key])
p["tuning"]["training_scenarios"]["count"] = count
json.dump(p, open(target, "w"), indent=2)
PY
args=(tune --problem "$work/problem.json" --max-evaluations 20 --no-figures --quiet)
seconds() { local s; s=$(date +%s.%N); "$@" 2> /dev/null; python3 -c "print($(date +%s.%N) - $s)"; }
t1=$(seconds ./build/quadtune "${args[@]}" --threads 1 --out "$work/t1")
t2=$(seconds ./build/quadtune "${args[@]}" --threads 2 --out "$work/t2")
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
tm=$(seconds mpirun -n 2 ./build/quadtune "${args[@]}" --threads 1 --out "$work/mpi")
for d in t2 mpi; do
  cmp "$work/t1/gains.json" "$work/$d/gains.json"
  cmp <(cut -d, -f1-3,5- "$work/t1/history.csv") <(cut -d, -f1-3,5- "$work/$d/history.csv")
done
evaluations=$(($(wc -l < "$work/t1/history.csv") - 1))
python3 -c "print(f'$count training scenarios, $evaluations evaluations: 1 thread {$t1:.2f} s, 2 threads {$t2:.2f} s '
               f'(efficiency {100*$t1/(2*$t2):.0f} %), 2 MPI ranks of 1 thread {$tm:.2f} s (efficiency {100*$t1/(2*$tm):.0f} %)')"
