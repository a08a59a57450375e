#!/usr/bin/env bash
# quadtune schema from the outside: --out writes what stdout shows, --check loads a file with its
# format's loader, and bad input exits with status 2 and says why.
source "$(dirname "$0")/cli_support.sh"

"$quadtune" schema --format airframe > "$work/stdout.json" || fail "schema --format airframe failed"
"$quadtune" schema --format airframe --out "$work/out.json" || fail "schema --out failed"
cmp -s "$work/stdout.json" "$work/out.json" || fail "--out wrote other bytes than stdout"
"$quadtune" schema --format problem --check "$src/problems/paper.json" > "$work/accepted" ||
  fail "--check refused problems/paper.json"
grep -qF "problems/paper.json: accepted as a problem file" "$work/accepted" || fail "--check said: $(cat "$work/accepted")"

expect_rejected() { expect_exit_2 "$1" - schema "${@:2}"; }  # <message fragment> <args...>

expect_rejected '"gains" is not a file format: one of airframe, gainset, problem, disturbance_set' --format gains
expect_rejected "--format is required" --check "$src/problems/paper.json"
expect_rejected 'x500.json: /format: value "quadtune.airframe" must be "quadtune.gainset"' \
  --format gainset --check "$src/problems/airframes/x500.json"
expect_rejected "--check and --out: give one of them" --format airframe --out "$work/x.json" \
  --check "$src/problems/airframes/x500.json"
[ ! -e "$work/x.json" ] || fail "a rejected run wrote its --out file"
# quadtune --version: the build and every dependency's version; no command at all is bad input.
"$quadtune" --version > "$work/version" || fail "quadtune --version failed"
grep -qE '^quadtune [0-9.]+ \(commit ([0-9a-f]+|unknown), [A-Za-z]+ build\)$' "$work/version" ||
  fail "--version's first line is not 'quadtune X.Y.Z (commit C, T build)': $(cat "$work/version")"
for dep in Eigen Ceres NLopt SUNDIALS nlohmann-json CLI11; do
  grep -qE "$dep [0-9]+\.[0-9]+" "$work/version" || fail "--version names no $dep version: $(cat "$work/version")"
done
"$quadtune" > /dev/null 2> "$work/stderr"
[ $? -eq 2 ] || fail "quadtune without a command did not exit 2"
grep -q "a command is required" "$work/stderr" || fail "quadtune without a command said: $(cat "$work/stderr")"
echo "ok"
