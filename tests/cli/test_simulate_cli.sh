#!/usr/bin/env bash
# quadtune simulate from the outside: a replay writes its files, the same input gives the same
# bytes, and bad input exits with status 2, names the problem and writes nothing.
set -u
quadtune=$1
src=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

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

expect_rejected() {  # expect_rejected <message fragment> <args...>
  local fragment=$1; shift
  local out="$work/rejected"
  rm -rf "$out"
  "$quadtune" simulate "$@" --out "$out" > "$work/stdout" 2> "$work/stderr"
  local status=$?
  [ "$status" -eq 2 ] || fail "expected exit status 2, got $status for: $*"
  grep -qF -- "$fragment" "$work/stderr" || fail "stderr lacks '$fragment': $(cat "$work/stderr")"
  [ ! -e "$out" ] || fail "a rejected run wrote $out"
}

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
echo "cli_simulate: all checks passed"
