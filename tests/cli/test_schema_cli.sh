#!/usr/bin/env bash
# quadtune schema from the outside: --out writes what stdout shows, --check loads a file with its
# format's loader, and bad input exits with status 2 and says why.
source "$(dirname "$0")/cli_support.sh"

"$quadtune" schema --format airframe > "$work/stdout.json" || fail "schema --format airframe failed"
"$quadtune" schema --format airframe --out "$work/out.json" || fail "schema --out failed"
cmp -s "$work/stdout.json" "$work/out.json" || fail "--out wrote other bytes than stdout"
"$quadtune" schema --format problem --check "$src/problems/paper.json" || fail "--check refused problems/paper.json"

expect_rejected() { expect_exit_2 "$1" - schema "${@:2}"; }  # <message fragment> <args...>

expect_rejected '"gains" is not a file format: one of airframe, gainset, problem, disturbance_set' --format gains
expect_rejected "--format is required" --check "$src/problems/paper.json"
expect_rejected 'x500.json: /format: value "quadtune.airframe" must be "quadtune.gainset"' \
  --format gainset --check "$src/problems/airframes/x500.json"
expect_rejected "--check and --out: give one of them" --format airframe --out "$work/x.json" \
  --check "$src/problems/airframes/x500.json"
[ ! -e "$work/x.json" ] || fail "a rejected run wrote its --out file"
echo "ok"
