#!/usr/bin/env bash
# quadtune robust from the outside: its files, the same bytes on 1 or 2 threads and on 2 MPI ranks,
# its final verdict is what `quadtune validate` gives for the kept gains on the same scenarios, and
# bad input exits 2 and writes nothing.
source "$(dirname "$0")/cli_support.sh"

harsh="$src/problems/disturbances/harsh.json"
problem="$work/harsh.json"
shortened_problem "$src/problems/crazyflie2_circle_harsh.json" "$problem" "
p['flight']['duration_s'] = 3.0
p['tuning']['training_scenarios'] = {'set': '$harsh', 'count': 2}
p['tuning']['optimizer']['stages'] = [{'optimizer': 'nlopt', 'algorithm': 'GN_CRS2_LM', 'max_evaluations': 30,
    'multistart': 1, 'ftol_rel': 1e-9, 'xtol_rel': 1e-9, 'max_time_s': 600.0}]
p['validation']['requirements'] = [{'metric': 'position_rms_error_m', 'percentile': 100, 'max': 0.002}]"
base=(--problem "$problem" --no-figures --quiet)
small=("${base[@]}" --rounds 2 --check-count 4 --count 6)
# same <file> <dir a> <dir b>: the file's bytes in both, but for the path of gains.json, which the
# validation record names (a/gains.json, b/gains.json).
same() { cmp -s "$2/$1" <(sed "s|$3/gains.json|$2/gains.json|g" "$3/$1"); }

"$quadtune" robust "${small[@]}" --threads 1 --out "$work/r1"
[ $? -eq 1 ] || fail "a verdict that cannot pass (2 mm) did not exit 1"
for f in gains.json robust.json history.csv validation/validation.json validation/scenarios.json; do
  [ -s "$work/r1/$f" ] || fail "robust wrote no $f"
done
/usr/bin/python3 - "$work/r1/robust.json" <<'PY' || fail "robust.json does not hold the rounds as run"
import json, sys
r = json.load(open(sys.argv[1]))
rounds = r["rounds"]
assert len(rounds) == 2, "two rounds: no check can pass"
assert rounds[0]["check"]["first_draw"] == 0 and rounds[1]["check"]["first_draw"] == 4, "each round its own draws"
assert rounds[0]["check"]["verdict"] == "FAIL" and rounds[0]["added_draws"], "a failed check adds draws"
assert rounds[1]["training_scenarios"] == 2 + len(rounds[0]["added_draws"]), "round 2 trains on the added draws"
assert all(0 <= d < 4 for d in rounds[0]["added_draws"]), "added draws are round 1's check draws"
assert rounds[1]["added_draws"] == [], "the last round adds nothing"
PY
"$quadtune" robust "${small[@]}" --threads 2 --out "$work/r2"
for f in gains.json robust.json validation/validation.json validation/scenarios.json; do  # history.csv: wall times
  same "$f" "$work/r1" "$work/r2" || fail "$f differs between 1 and 2 threads"
done
# The final verdict is validate's on the set's own scenarios, for the kept gains.
"$quadtune" validate --problem "$problem" --gains "$work/r1/gains.json" --set "$harsh" --count 6 --no-figures \
  --quiet --out "$work/v"
[ $? -eq 1 ] || fail "validate of the kept gains did not fail as the robust verdict did"
for f in validation.json scenarios.json scenarios.csv aggregates.csv; do
  cmp -s "$work/r1/validation/$f" "$work/v/$f" || fail "validation/$f is not what validate writes"
done
command -v mpirun > /dev/null || fail "mpirun is missing: scripts/setup.sh installs openmpi-bin"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
mpirun -n 2 "$quadtune" robust "${small[@]}" --threads 1 --out "$work/mpi" > "$work/mpi.log" 2>&1
[ $? -eq 1 ] || fail "mpirun -n 2 quadtune robust did not exit 1: $(tail -5 "$work/mpi.log")"
for f in gains.json robust.json validation/validation.json; do
  same "$f" "$work/r1" "$work/mpi" || fail "$f differs between one process and two MPI ranks"
done

expect_exit_2 "--rounds" "$work/bad" robust "${base[@]}" --rounds 0 --out "$work/bad"
expect_exit_2 "--check-count" "$work/bad" robust "${base[@]}" --check-count 2x --out "$work/bad"
expect_exit_2 "--count: value 1001 is out of range" "$work/bad" robust "${base[@]}" --count 1001 --out "$work/bad"
/usr/bin/python3 -c "
import json, sys
d = json.load(open(sys.argv[1]))
d['entries'] = [e for e in d['entries'] if e['type'] == 'scenario']
json.dump(d, open(sys.argv[2], 'w'))" "$src/problems/disturbances/paper.json" "$work/fixed.json"
expect_exit_2 "has no monte_carlo entry" "$work/bad" robust "${small[@]}" --set "$work/fixed.json" --out "$work/bad"
shortened_problem "$src/problems/crazyflie2_circle.json" "$work/no_set.json" "p['flight']['duration_s'] = 3.0"
expect_exit_2 "names no single disturbance set" "$work/bad" robust --problem "$work/no_set.json" --out "$work/bad"
echo "cli_robust: ok"
