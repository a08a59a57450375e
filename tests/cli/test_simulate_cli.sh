#!/usr/bin/env bash
# quadtune simulate from the outside: a replay writes its files, the same input gives the same
# bytes, and bad input exits with status 2, names the problem and writes nothing.
source "$(dirname "$0")/cli_support.sh"

"$quadtune" simulate --airframe "$src/problems/airframes/x500.json" \
  --rotor-commands "$src/problems/replays/x500_manoeuvre.csv" --out "$work/a" --quiet || fail "replay failed"
[ -s "$work/a/trace.csv" ] && [ -s "$work/a/flight.json" ] || fail "replay wrote no trace"
rows=$(($(wc -l < "$work/a/trace.csv") - 1))
[ "$rows" -eq 5001 ] || fail "expected 5001 trace rows (5 s at 1 kHz plus t=0), got $rows"
head -1 "$work/a/trace.csv" | grep -q '^time_s,x_m,y_m,z_m,vx_mps' || fail "unexpected trace header"
"$quadtune" simulate --airframe "$src/problems/airframes/x500.json" \
  --rotor-commands "$src/problems/replays/x500_manoeuvre.csv" --out "$work/b" --quiet || fail "second replay failed"
cmp -s "$work/a/trace.csv" "$work/b/trace.csv" || fail "the same replay gave different bytes"
"$quadtune" simulate --airframe "$src/problems/airframes/x500.json" --integrator cvode \
  --rotor-commands "$src/problems/replays/x500_manoeuvre.csv" --out "$work/c" --quiet || fail "cvode replay failed"

expect_rejected() { expect_exit_2 "$1" "$work/rejected" simulate "${@:2}" --out "$work/rejected"; }

printf '{"format": "quadtune.airframe"}' > "$work/bad_airframe.json"
expect_rejected "bad_airframe.json: /version: missing required key" \
  --airframe "$work/bad_airframe.json" --rotor-commands "$src/problems/replays/x500_manoeuvre.csv"
printf 'time_s,omega1_radps,omega2_radps,omega3_radps,omega4_radps\n0,1,2,3,oops\n' > "$work/bad.csv"
expect_rejected "bad.csv: line 2: column omega4_radps" \
  --airframe "$src/problems/airframes/x500.json" --rotor-commands "$work/bad.csv"
expect_rejected "--rate" --airframe "$src/problems/airframes/x500.json" \
  --rotor-commands "$src/problems/replays/x500_manoeuvre.csv" --rate -5
expect_rejected "--integrator" --airframe "$src/problems/airframes/x500.json" \
  --rotor-commands "$src/problems/replays/x500_manoeuvre.csv" --integrator euler

# Every numeric option is finite and in range or refused with exit status 2 (issue 12: NaN passed
# CLI11's range checks). Each command's own writer must leave nothing behind.
replay=(--airframe "$src/problems/airframes/x500.json" --rotor-commands "$src/problems/replays/x500_manoeuvre.csv")
for bad in nan inf -inf; do
  expect_rejected "--duration" "${replay[@]}" --duration "$bad"
  expect_rejected "--rate" "${replay[@]}" --rate "$bad"
  expect_rejected "--rtol" "${replay[@]}" --integrator cvode --rtol "$bad"
  expect_rejected "--atol" "${replay[@]}" --integrator cvode --atol "$bad"
done
expect_rejected "--duration" --problem "$src/problems/paper.json" --duration nan
expect_rejected "--seed" --problem "$src/problems/paper.json" --seed nan
expect_rejected_command() {  # expect_rejected_command <message fragment> <path that must not appear> <args...>
  local fragment=$1 out=$2; shift 2
  rm -rf "$out"
  timeout 60 "$quadtune" "$@" > "$work/stdout" 2> "$work/stderr"
  local status=$?
  [ "$status" -eq 2 ] || fail "expected exit status 2, got $status for: $*"
  grep -qF -- "$fragment" "$work/stderr" || fail "stderr lacks '$fragment': $(cat "$work/stderr")"
  [ ! -e "$out" ] || fail "a rejected run wrote $out"
}
for bad in nan inf; do
  expect_rejected_command "--rate" "$work/gains.json" init-gains --airframe "$src/problems/airframes/x500.json" \
    --rate "$bad" --out "$work/gains.json"
  expect_rejected_command "--max-time" "$work/tuned" tune --problem "$src/problems/paper.json" --max-time "$bad" \
    --out "$work/tuned" --quiet
done
expect_rejected_command "--threads" "$work/tuned" tune --problem "$src/problems/paper.json" --threads nan --out "$work/tuned"
expect_rejected_command "--max-evaluations" "$work/tuned" tune --problem "$src/problems/paper.json" \
  --max-evaluations nan --out "$work/tuned"

# Input files: a directory, a FIFO (never blocks: timeout fails the test) and a value that overflows
# a double each exit 2 naming the file.
mkdir "$work/a_directory.json"
expect_rejected "$work/a_directory.json: is a directory" --problem "$work/a_directory.json"
mkfifo "$work/fifo.json"
expect_rejected_command "$work/fifo.json: is a FIFO" "$work/rejected" simulate --airframe "$work/fifo.json" \
  --rotor-commands "$src/problems/replays/x500_manoeuvre.csv" --out "$work/rejected"
sed 's/"mass_kg": [0-9.e+-]*/"mass_kg": 1e400/' "$src/problems/airframes/x500.json" > "$work/overflow.json"
grep -q '1e400' "$work/overflow.json" || fail "could not plant 1e400 in the airframe"
expect_rejected "$work/overflow.json: /mass_kg: number 1e400" --airframe "$work/overflow.json" \
  --rotor-commands "$src/problems/replays/x500_manoeuvre.csv"

# Scenario k of a disturbance set: the metrics record the set's SHA-256, k and the drawn values, and
# flying k alone twice gives the same bytes.
set_file="$src/problems/disturbances/moderate.json"
for run in d e; do
  "$quadtune" simulate --problem "$src/problems/paper.json" --set "$set_file" --scenario 3 --duration 0.5 \
    --no-figures --quiet --out "$work/$run" || fail "simulate --set failed"
done
cmp -s "$work/d/trace.csv" "$work/e/trace.csv" || fail "scenario 3 of a set flew differently twice"
sha=$(sha256sum "$set_file" | cut -d' ' -f1)
grep -q "\"sha256\": \"$sha\"" "$work/d/metrics.json" || fail "metrics.json lacks the set's SHA-256"
grep -q '"index": 3' "$work/d/metrics.json" || fail "metrics.json lacks the scenario index"
grep -q '"/disturbances/0/bound/0"' "$work/d/metrics.json" || fail "metrics.json lacks the drawn values"
printf '{"format": "quadtune.disturbance_set", "version": 1, "name": "x", "description": "", "entries": [{"type": "monte_carlo", "seed": 1, "count": 2, "template": {"name": "t", "mass_error": 0.1, "inertia_error": 0.1, "disturbances": []}, "parameters": [{"path": "/mass_error", "distribution": {"type": "uniform", "low": 1.0, "high": 1.5}}]}]}' > "$work/bad_set.json"
expect_rejected "bad_set.json: /entries/0/template/mass_error: value" \
  --problem "$src/problems/paper.json" --set "$work/bad_set.json" --scenario 0
expect_rejected "--scenario: value 1000 is out of range" \
  --problem "$src/problems/paper.json" --set "$set_file" --scenario 1000
expect_rejected "--set FILE and --scenario K go together" --problem "$src/problems/paper.json" --set "$set_file"
# se3 flies position mode only: an attitude-mode se3 gain set is refused by init-gains and by the loader.
expect_rejected_command "se3 flies position mode only" "$work/se3_attitude.json" init-gains \
  --airframe "$src/problems/airframes/crazyflie2.json" --controller se3 --mode attitude --out "$work/se3_attitude.json"
python3 -c 'import json, sys; g = json.load(open(sys.argv[1])); g["mode"] = "attitude"; g.pop("outer_loop"); json.dump(g, open(sys.argv[2], "w"))' \
  "$src/problems/gainsets/crazyflie2_se3.json" "$work/se3_attitude.json"
expect_rejected "se3_attitude.json: /mode: value \"attitude\": controller \"se3\" flies position mode only" \
  --problem "$src/problems/crazyflie2_circle.json" --gains "$work/se3_attitude.json"
echo "cli_simulate: all checks passed"
