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
# The shipped replay (docs/commands.md §3, results/x500_replay) is what this build flies.
cmp -s "$work/a/trace.csv" "$src/results/x500_replay/trace.csv" ||
  fail "results/x500_replay/trace.csv is stale: re-run the replay command of docs/commands.md §3 with --force"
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
# CLI11's refusals begin as quadtune's own do.
expect_rejected "quadtune: error: --integrator: euler not in {rk4,cvode}" --airframe \
  "$src/problems/airframes/x500.json" --rotor-commands "$src/problems/replays/x500_manoeuvre.csv" --integrator euler
expect_rejected "quadtune: error: --seed:" --problem "$src/problems/paper.json" --seed abc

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
# An empty value was taken for 0 and hex read as a number (CLI11's conversions): refused by name.
for option in --position --velocity --attitude --body-rates; do
  for bad in '' 0x10 1e; do
    expect_rejected "$option: \"$bad\" is not a decimal number" "${replay[@]}" "$option" 0 "$bad" 0
  done
done
expect_rejected '--rotor-speeds: "" is not a decimal number' "${replay[@]}" --rotor-speeds 900 900 900 ''
expect_rejected '--duration: "0x1" is not a decimal number' "${replay[@]}" --duration 0x1
expect_rejected '--substeps: "0x2" is not a whole number' "${replay[@]}" --substeps 0x2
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

# Ctrl-C during a flight: simulate had no handler and left its partial trace.csv.tmp.<pid> (200 MB
# for an hour's replay); now the flight stops at the next control period, exit 130, nothing left.
# Job control on (set -m): the background job takes SIGINT as from a terminal, not ignored.
set -m
"$quadtune" simulate "${replay[@]}" --duration 3600 --no-figures --out "$work/stopped" 2> "$work/stderr" &
pid=$!
set +m
for _ in $(seq 1 600); do
  [ -s "$work/stopped/trace.csv.tmp.$pid" ] && break
  sleep 0.01
done
kill -INT "$pid" 2> /dev/null || fail "the hour's replay ended before the signal"
wait "$pid"
status=$?
[ "$status" -eq 130 ] || fail "simulate stopped by SIGINT exited $status, not 130"
grep -qF "quadtune simulate: interrupted by signal 2" "$work/stderr" || fail "stderr: $(cat "$work/stderr")"
[ ! -e "$work/stopped" ] || fail "an interrupted simulate left $(ls -a "$work/stopped")"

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

# The trace's numbers are printf's %.10g, cell for cell (std::to_chars, docs/formats.md §10.3).
python3 - "$work/a/trace.csv" <<'PY' || fail "the trace is not written as %.10g"
import csv, sys
rows = list(csv.reader(open(sys.argv[1])))
for r in rows[1:]:
    for x in r:
        assert x == "%.10g" % float(x), x
PY
# --trace-precision full: the shortest round-trip text, so other bytes, same rows.
"$quadtune" simulate "${replay[@]}" --trace-precision full --out "$work/full" --quiet || fail "--trace-precision full failed"
cmp -s "$work/full/trace.csv" "$work/a/trace.csv" && fail "--trace-precision full wrote the %.10g bytes"
[ "$(wc -l < "$work/full/trace.csv")" -eq "$(wc -l < "$work/a/trace.csv")" ] || fail "full precision changed the rows"
python3 - "$work/full/trace.csv" "$work/a/trace.csv" <<'PY' || fail "full precision does not agree with %.10g"
import csv, sys
full, ten = (list(csv.reader(open(f))) for f in sys.argv[1:])
assert full[0] == ten[0]
for a, b in zip(full[1:], ten[1:]):
    for x, y in zip(a, b):
        assert float("%.10g" % float(x)) == float(y) or abs(float(x) - float(y)) <= 1e-9 * abs(float(y)), (x, y)
assert max(len(x) for r in full[1:] for x in r) > 12
PY
expect_rejected "--trace-precision" "${replay[@]}" --trace-precision 17
# The closed loop's trace too: the same rows, %.10g by default, round-trip text with full.
for precision in 10 full; do
  "$quadtune" simulate --problem "$src/problems/paper.json" --duration 0.2 --trace-precision "$precision" --no-figures \
    --quiet --out "$work/closed_$precision" || fail "closed loop --trace-precision $precision failed"
done
python3 - "$work/closed_full/trace.csv" "$work/closed_10/trace.csv" <<'PY' || fail "the closed loop's full trace does not round to its %.10g trace"
import csv, sys
full, ten = (list(csv.reader(open(f))) for f in sys.argv[1:])
assert full[0] == ten[0] and len(full) == len(ten) == 202
for a, b in zip(full[1:], ten[1:]):
    for x, y in zip(a, b):
        assert "%.10g" % float(x) == y, (x, y)
assert any(x != y for a, b in zip(full[1:], ten[1:]) for x, y in zip(a, b))
PY

# Options a flight does not use are refused, never ignored (docs/formats.md §10.2).
expect_rejected "--rtol: a CVODE tolerance, but the flight integrates with rk4" "${replay[@]}" --rtol 1e-9
expect_rejected "--atol: a CVODE tolerance" "${replay[@]}" --integrator rk4 --atol 1e-9
expect_rejected "--substeps: RK4 steps per control period, but the flight integrates with cvode" \
  "${replay[@]}" --integrator cvode --substeps 4
for closed_loop_option in "--seed 3" "--nominal" "--validation-sample 0" "--gains $src/problems/gainsets/paper_nntsmc.json" \
                          "--set $set_file" "--scenario 1"; do
  # shellcheck disable=SC2086
  expect_rejected "${closed_loop_option%% *}: an option of a closed-loop flight" "${replay[@]}" $closed_loop_option
done
expect_rejected "--position: an option of the open-loop replay" --problem "$src/problems/paper.json" --position 0 0 1
expect_rejected "--airframe: an option of the open-loop replay" --problem "$src/problems/paper.json" \
  --airframe "$src/problems/airframes/x500.json"
expect_rejected "--rtol: a CVODE tolerance" --problem "$src/problems/paper.json" --rtol 1e-9

# The initial state: each value finite and in range, else exit 2 naming the option.
"$quadtune" simulate "${replay[@]}" --duration 0.01 --velocity 1 -2 0.5 --attitude 0.1 -0.2 0.3 --body-rates 0.5 0 -1 \
  --rotor-speeds 700 710 720 730 --position 1 2 3 --out "$work/init" --quiet || fail "initial-state options failed"
python3 - "$work/init/trace.csv" <<'PY' || fail "the trace does not start at the given initial state"
import csv, math, sys
r = next(csv.DictReader(open(sys.argv[1])))
want = {"x_m": 1, "y_m": 2, "z_m": 3, "vx_mps": 1, "vy_mps": -2, "vz_mps": 0.5, "roll_rad": 0.1, "pitch_rad": -0.2,
        "yaw_rad": 0.3, "p_radps": 0.5, "q_radps": 0, "r_radps": -1, "omega1_radps": 700, "omega2_radps": 710,
        "omega3_radps": 720, "omega4_radps": 730, "cmd1_radps": 757.5}
for k, v in want.items():
    assert abs(float(r[k]) - v) <= 1e-9, (k, r[k], v)
PY
head -2 "$work/a/trace.csv" | tail -1 | cut -d, -f18-21 | grep -qx '757.5,757.5,757.5,757.5' \
  || fail "the rotors do not start at the first row's speeds by default"
for bad in "--velocity 0 nan 0" "--velocity 101 0 0" "--attitude 0 1.6 0" "--attitude 3.2 0 0" "--attitude 0 0 inf" \
            "--body-rates 0 0 -101" "--rotor-speeds 700 700 700 1000.5" "--rotor-speeds -1 700 700 700" \
            "--position 0 0 1e5"; do
  # shellcheck disable=SC2086
  expect_rejected "${bad%% *}: value" "${replay[@]}" $bad
done

# Rotor-command files: each rule refuses with file, line and column (docs/formats.md §10.1).
header='time_s,omega1_radps,omega2_radps,omega3_radps,omega4_radps'
printf '%s\n0,757.5,757.5,757.5,0x2F5\n1,757.5,757.5,757.5,757.5\n' "$header" > "$work/hex.csv"
expect_rejected "hex.csv: line 2: column omega4_radps: \"0x2F5\" is not a finite number: hexadecimal" \
  --airframe "$src/problems/airframes/x500.json" --rotor-commands "$work/hex.csv"
printf '%s\n0,757.5,757.5,757.5,757.5\n1,1e300,757.5,757.5,757.5\n' "$header" > "$work/fast.csv"
expect_rejected "fast.csv: line 3: column omega1_radps: value 1e300 is out of range: must be in [0, 1000]" \
  --airframe "$src/problems/airframes/x500.json" --rotor-commands "$work/fast.csv"
printf '\xEF\xBB\xBF%s\n0,757.5,757.5,757.5,757.5\n1,757.5,757.5,757.5,757.5\n' "$header" > "$work/bom.csv"
expect_rejected "bom.csv: line 1: UTF-8 byte-order mark" --airframe "$src/problems/airframes/x500.json" --rotor-commands "$work/bom.csv"
printf '%s\n0,757.5,757.5,757.5,757.5\n0.0105,767.5,757.5,757.5,757.5\n1,757.5,757.5,757.5,757.5\n' "$header" > "$work/offgrid.csv"
expect_rejected "offgrid.csv: line 3: column time_s: 0.0105 s is 0.5 of a control period after tick 10 at 1000 Hz" \
  --airframe "$src/problems/airframes/x500.json" --rotor-commands "$work/offgrid.csv"
"$quadtune" simulate --airframe "$src/problems/airframes/x500.json" --rotor-commands "$work/offgrid.csv" --rate 2000 \
  --out "$work/offgrid_2k" --quiet || fail "a row on the 2 kHz grid was refused at 2 kHz"
printf '%s\n0,757.5,757.5,757.5,757.5\n' "$header" > "$work/one_row.csv"
expect_rejected "one_row.csv: a single command row: the last row's time is the end of the flight" \
  --airframe "$src/problems/airframes/x500.json" --rotor-commands "$work/one_row.csv"

# The RK4 step longer than the motor time constant (x500: 0.0125 s) warns on stderr, even --quiet.
"$quadtune" simulate "${replay[@]}" --rate 50 --out "$work/slow" --quiet 2> "$work/stderr" || fail "a 50 Hz replay failed"
grep -qF "warning: the RK4 step 1/(rate * substeps) = 0.02 s exceeds the motor time constant tau_m = 0.0125 s" "$work/stderr" \
  || fail "no RK4 step warning at 50 Hz: $(cat "$work/stderr")"
grep -qF -- "give --substeps 2 or more" "$work/stderr" || fail "the warning does not say how many substeps"
"$quadtune" simulate "${replay[@]}" --rate 50 --substeps 2 --out "$work/slow2" --quiet 2> "$work/stderr" || fail "50 Hz x 2 failed"
[ ! -s "$work/stderr" ] || fail "a warning with h = tau_m / 1.25: $(cat "$work/stderr")"
"$quadtune" simulate "${replay[@]}" --rate 80 --out "$work/slow3" --quiet 2> "$work/stderr" || fail "80 Hz failed"
[ ! -s "$work/stderr" ] || fail "a warning with h = tau_m exactly: $(cat "$work/stderr")"
echo "cli_simulate: all checks passed"
