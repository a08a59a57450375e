#!/usr/bin/env bash
# quadtune validate and merge from the outside: the same bytes on 1 or 2 threads and from merged
# shards, any scenario re-flown alone by simulate gives the metrics of the validation, the record
# binds the verdict to the inputs' SHA-256, a failed requirement exits 1 and names itself, and bad
# input exits 2 and writes nothing.
source "$(dirname "$0")/cli_support.sh"

problem="$src/problems/paper.json"
gains="$src/results/paper/gains.json"
set_file="$src/problems/disturbances/moderate.json"
base=(--problem "$problem" --gains "$gains" --set "$set_file")
inputs=("${base[@]}" --count 6)
common=("${inputs[@]}" --quiet)

"$quadtune" validate "${common[@]}" --threads 1 --out "$work/t1" || fail "validate on 1 thread failed"
"$quadtune" validate "${common[@]}" --threads 2 --out "$work/t2" || fail "validate on 2 threads failed"
for i in 1 2 3; do
  "$quadtune" validate "${common[@]}" --shard "$i/3" --out "$work/shards" || fail "shard $i/3 failed"
done
"$quadtune" merge "$work"/shards/shard-*-of-3.json --out "$work/merged" --quiet || fail "merge failed"
for f in validation.json scenarios.json scenarios.csv aggregates.csv report.html requirement_margins.png \
         error_distributions.png worst_scenario/trace.csv; do
  [ -s "$work/t1/$f" ] || fail "validate wrote no $f"
  cmp -s "$work/t1/$f" "$work/t2/$f" || fail "$f differs between 1 and 2 threads"
  cmp -s "$work/t1/$f" "$work/merged/$f" || fail "$f differs between a single run and merged shards"
done
# Two MPI ranks (oversubscribed, allowed as root as CI runs): the bytes of a single process.
command -v mpirun > /dev/null || fail "mpirun is missing: scripts/setup.sh installs openmpi-bin"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
mpirun -n 2 "$quadtune" validate "${common[@]}" --threads 1 --out "$work/mpi" > "$work/mpi.log" 2>&1 ||
  fail "mpirun -n 2 quadtune validate failed: $(tail -5 "$work/mpi.log")"
for f in validation.json scenarios.json scenarios.csv aggregates.csv report.html; do
  cmp -s "$work/t1/$f" "$work/mpi/$f" || fail "$f differs between one process and two MPI ranks"
done
mpirun -n 2 "$quadtune" validate "${base[@]}" --count 0 --out "$work/mpi_rejected" > "$work/mpi.log" 2>&1
status=$?
[ "$status" -eq 2 ] || fail "bad input under mpirun exited with $status, not 2"
[ ! -e "$work/mpi_rejected" ] || fail "bad input under mpirun wrote $work/mpi_rejected"
# Ctrl-C under mpirun: mpirun sends the ranks SIGTERM, which killed rank 0 at once and left its
# staging directory; now each rank stops after its flight in the air and nothing is left.
"${default_sigint[@]}" mpirun -n 2 "$quadtune" validate "${base[@]}" --threads 1 --no-figures --out "$work/mpi_stopped" > "$work/mpi.log" 2>&1 &
pid=$!
wait_for_staging mpi_stopped
kill -INT "$pid" 2> /dev/null || fail "validate under mpirun ended before Ctrl-C"
wait "$pid"
[ ! -e "$work/mpi_stopped" ] || fail "validate stopped under mpirun wrote $work/mpi_stopped"
! ls -a "$work" | grep -q '\.tmp\.' || fail "validate stopped under mpirun left a temporary: $(ls -a "$work")"
grep -q 'src="data:image/png;base64,' "$work/t1/report.html" || fail "report.html embeds no figure"
! grep -q 'src="[^d]' "$work/t1/report.html" || fail "report.html refers to a file outside itself"

/usr/bin/python3 - "$work" "$problem" "$gains" "$set_file" "$quadtune" <<'PY' || fail "record or re-flight check failed"
import hashlib, json, subprocess, sys
work, problem, gains, set_file, quadtune = sys.argv[1:]
record = json.load(open(f"{work}/t1/validation.json"))
sha = lambda p: hashlib.sha256(open(p, "rb").read()).hexdigest()
inputs = record["inputs"]
assert inputs["problem"]["sha256"] == sha(problem), "problem sha256"
assert inputs["gain_set"]["sha256"] == sha(gains), "gain set sha256"
assert inputs["scenarios"]["sha256"] == sha(set_file), "set sha256"
assert record["verdict"] in ("pass", "fail") and inputs["count"] == 6
scenarios = json.load(open(f"{work}/t1/scenarios.json"))["scenarios"]
assert [s["index"] for s in scenarios] == list(range(6))
for k in (0, 4):
    out = f"{work}/alone{k}"
    subprocess.run([quadtune, "simulate", "--problem", problem, "--gains", gains, "--set", set_file,
                    "--scenario", str(k), "--no-figures", "--quiet", "--out", out], check=True)
    alone = json.load(open(f"{out}/metrics.json"))["metrics"]
    assert alone == scenarios[k]["metrics"], f"scenario {k} re-flown alone differs"
PY

# A requirement the gains cannot meet: exit 1, and the terminal names it, its value and its scenario.
cat > "$work/strict.json" <<'JSON'
{"format": "quadtune.requirements", "version": 1, "name": "strict", "description": "beyond reach",
 "requirements": [{"metric": "rms_error.z", "percentile": 50, "max": 1e-6},
                  {"metric": "crashed_scenarios", "max": 0}]}
JSON
"$quadtune" validate "${inputs[@]}" --requirements "$work/strict.json" --no-figures --out "$work/strict" \
  > "$work/stdout" 2> "$work/stderr"
status=$?
[ "$status" -eq 1 ] || fail "a failed requirement gave exit status $status, not 1"
grep -q '^FAIL: 1 of 2 requirements hold; 6 scenarios' "$work/stdout" ||
  fail "the FAIL verdict does not count the requirements that hold: $(cat "$work/stdout")"
grep -q 'FAIL  p50 of rms_error.z <= 1e-06: value [0-9.e-]*, margin -[0-9.e-]*, scenario [0-5]' "$work/stdout" ||
  fail "the failed requirement is not named with value, margin and scenario: $(cat "$work/stdout")"
grep -q '"verdict": "fail"' "$work/strict/validation.json" || fail "validation.json does not record the failure"
grep -q '^  evidence: 6 of 6 scenarios failed' "$work/stdout" || fail "the evidence line does not count the failures"
grep -q '"failure_probability_bound": 1.0' "$work/strict/validation.json" || fail "6 failures of 6 bound nothing"

# --margins: on the terminal and in validation.json, within the searched ranges.
"$quadtune" validate "${common[@]}" --margins --margin-count 3 --margin-max-delay 8 --no-figures --out "$work/margins" ||
  fail "validate --margins failed"
/usr/bin/python3 - "$work/margins/validation.json" <<'PY' || fail "validation.json holds no margins"
import json, sys
m = json.load(open(sys.argv[1]))["margins"]
assert m["scenarios"] == 3 and m["nominal_holds"], m
assert 0.5 <= m["loop_gain"]["down"] <= 1.0 <= m["loop_gain"]["up"] <= 2.0, m
assert 0 <= m["delay"]["ticks"] <= 8 and m["delay"]["searched_ticks"] == 8, m
PY
expect_exit_2 "--margin-steps" "$work/bad_margins" validate "${common[@]}" --margins --margin-steps 0 --out "$work/bad_margins"

# The worst-case search: never better than where it starts, written as a set that simulate flies to
# the same metrics.
"$quadtune" validate --problem "$problem" --gains "$gains" --set "$src/problems/disturbances/severe.json" --count 8 \
  --worst-case --worst-case-evaluations 12 --no-figures --quiet --out "$work/worst"
status=$?
[ "$status" -le 1 ] || fail "validate --worst-case exited with $status"
/usr/bin/python3 - "$work" "$problem" "$gains" "$quadtune" <<'PY' || fail "worst-case check failed"
import json, subprocess, sys
work, problem, gains, quadtune = sys.argv[1:]
w = json.load(open(f"{work}/worst/worst_case/worst_case.json"))
summary = json.load(open(f"{work}/worst/validation.json"))["worst_case"]
assert summary["score"] == w["score"] and summary["evaluations"] == w["evaluations"] == 12
assert w["score"] <= w["start_score"], "the search ended worse than it started"
assert w["score"] == min(w["history"]) and len(w["history"]) == 12
assert w["start_scenario"] == json.load(open(f"{work}/worst/validation.json"))["worst_scenario"]
subprocess.run([quadtune, "simulate", "--problem", problem, "--gains", gains, "--set",
                f"{work}/worst/worst_case/worst_case_set.json", "--scenario", str(w["replay"]["scenario"]),
                "--no-figures", "--quiet", "--out", f"{work}/worst_replay"], check=True)
assert json.load(open(f"{work}/worst_replay/metrics.json"))["metrics"] == w["metrics"], "the replay differs"
PY

expect_rejected() { expect_exit_2 "$1" "$work/rejected" "${@:2}" --out "$work/rejected"; }  # <fragment> <command args...>
expect_rejected "--count: value 0 is out of range" validate "${base[@]}" --count 0
expect_rejected "--count: value -1 is out of range" validate "${base[@]}" --count -1  # was taken as "not given"
expect_rejected "--count: value 100000 is out of range" validate "${base[@]}" --count 100000
expect_rejected "--shard: \"4/3\" must be I/N" validate "${common[@]}" --shard 4/3
# "" was taken for "not given" and flew the whole validation; sscanf wrapped 2^32 + 1 to 1/1.
expect_rejected "--shard: \"\" must be I/N" validate "${common[@]}" --shard ''
expect_rejected "--shard: \"4294967297/4294967297\" must be I/N" validate "${common[@]}" --shard 4294967297/4294967297
expect_rejected "--shard: \"+1/2\" must be I/N" validate "${common[@]}" --shard +1/2
expect_rejected '--count: "0x2" is not a whole number' validate "${base[@]}" --count 0x2  # CLI11 read hex
expect_rejected "--worst-case: searches the parameter box of a disturbance set" validate --problem "$problem" --worst-case
expect_rejected "--worst-case-algorithm: \"LD_LBFGS\" is not an NLopt derivative-free algorithm" validate \
  "${common[@]}" --worst-case --worst-case-algorithm LD_LBFGS
for bad in nan inf -inf 0.6; do  # NaN passes CLI11's Range: the search's own rules refuse it
  expect_rejected "--worst-case-step: value $bad is out of range: must be in [1e-06, 0.5]" validate \
    "${common[@]}" --worst-case --worst-case-step "$bad"
done
expect_rejected '--threads: "2.5" is not a whole number in [1, 256]' validate "${common[@]}" --threads 2.5
expect_rejected "no_such_set.json" validate --problem "$problem" --set "$work/no_such_set.json"
printf '{"format": "quadtune.requirements", "version": 1, "name": "x", "description": "",
  "requirements": [{"metric": "rms_error.x", "percentile": 95, "max": 1}]}' > "$work/bad_req.json"
expect_rejected "bad_req.json: /requirements/0/metric" validate "${common[@]}" --requirements "$work/bad_req.json"
expect_rejected "gainsets/paper_pid.json" validate --problem "$src/problems/x500_figure_eight.json" \
  --gains "$src/problems/gainsets/paper_pid.json"
# Shards whose inputs changed since they were flown are refused.
cp "$gains" "$work/gains.json"
"$quadtune" validate --problem "$problem" --gains "$work/gains.json" --set "$set_file" --count 2 --quiet --shard 1/1 --out "$work/changed" || fail "shard 1/1 failed"
printf ' ' >> "$work/gains.json"
expect_rejected "have changed since it was written" merge "$work/changed/shard-1-of-1.json"
expect_rejected "shard 2 of 3 is missing" merge "$work/shards/shard-1-of-3.json" "$work/shards/shard-3-of-3.json"
echo "ok: validate and merge"
