#!/usr/bin/env bash
# quadtune export from the outside: the gate refuses a gain set without a passing validation record
# for its exact bytes (none, another gain set's, a failing one) and writes nothing; --force passes and
# says "forced" in the provenance; an existing file is never overwritten without --force; the JSON
# export loads and equals the source but for provenance.export; the ROS 2 file parses as YAML with
# the gain set's values exactly; the odd ratios are priced and --snap exports them.
source "$(dirname "$0")/cli_support.sh"

problem="$src/problems/paper.json"
gains="$src/results/paper/gains.json"
# The problem's requirements and a failure probability of at most 0.6 at 95 %, which 4 scenarios
# none failing give (1 - 0.05^(1/4) = 0.527).
requirements_with() {  # requirements_with <max> <confidence> <file>: the problem's, plus evidence
  /usr/bin/python3 - "$problem" "$1" "$2" "$3" <<'PY'
import json, sys
p = json.load(open(sys.argv[1]))
req = p["validation"]["requirements"] + [
    {"metric": "failure_probability", "confidence": float(sys.argv[3]), "max": float(sys.argv[2])}]
json.dump({"format": "quadtune.requirements", "version": 1, "name": "evidence", "description": "test",
           "requirements": req}, open(sys.argv[4], "w"))
PY
}
requirements_with 0.6 0.95 "$work/loose.json"
"$quadtune" validate --problem "$problem" --gains "$gains" --count 4 --requirements "$work/loose.json" --no-figures \
  --quiet --out "$work/valid" || fail "validate of the shipped gains failed"
# Without a failure_probability requirement the gate applies 5 % at 95 %: 4 scenarios cannot give it.
"$quadtune" validate --problem "$problem" --gains "$gains" --count 4 --no-figures --quiet --out "$work/thin" ||
  fail "validate of the shipped gains on the problem's requirements failed"
expect_exit_2 "passes on too little evidence for a deployment: 0 of 4 scenarios failed" "$work/out.json" export \
  --gains "$gains" --format json --validation "$work/thin/validation.json" --out "$work/out.json"
grep -qF "the export gate's default asks at most 0.05" "$work/stderr" || fail "the refusal does not name the default bound"
grep -qF "validate again with --count 59 or more" "$work/stderr" || fail "the refusal does not say how many scenarios"
# A requirement of 5 % at 95 % over 4 scenarios: validate says up front it needs 59, the verdict is
# "not enough evidence", and export asks for more scenarios.
requirements_with 0.05 0.95 "$work/strict.json"
"$quadtune" validate --problem "$problem" --gains "$gains" --count 4 --requirements "$work/strict.json" --no-figures \
  --out "$work/too_few" > "$work/stdout" 2> "$work/stderr"
[ $? -eq 1 ] || fail "a verdict on too few scenarios did not exit 1"
grep -qF "failure probability <= 0.05 at 95 % confidence needs at least 59 scenarios, none failing; this run flies 4: too few" \
  "$work/stderr" || fail "validate does not say up front how many scenarios the evidence needs: $(cat "$work/stderr")"
grep -q "^NOT ENOUGH EVIDENCE: " "$work/stdout" || fail "the verdict is not NOT ENOUGH EVIDENCE: $(head -3 "$work/stdout")"
grep -qF '"verdict": "not_enough_evidence"' "$work/too_few/validation.json" || fail "validation.json's verdict"
expect_exit_2 'records the verdict "not_enough_evidence"' "$work/out.json" export --gains "$gains" --format json \
  --validation "$work/too_few/validation.json" --out "$work/out.json"
grep -qF "validate again with --count 59 or more" "$work/stderr" || fail "the refusal does not ask for 59 scenarios"
other="$work/other_gains.json"
sed 's/"note": "/"note": "edited /' "$gains" > "$other"  # the same gains, other bytes: another gain set
cp "$other" "$work/other_copy.json"

expect_exit_2 "no validation record" "$work/out.json" export --gains "$gains" --format json --out "$work/out.json"
grep -qF "quadtune validate --problem P --gains" "$work/stderr" || fail "the refusal does not say how to get a record"
expect_exit_2 "validated another gain set" "$work/out.json" export --gains "$other" --format json \
  --validation "$work/valid/validation.json" --out "$work/out.json"
# A hand-edited record: its verdict must follow from its own contents.
edited() {  # edited <python statement on r> <file>
  /usr/bin/python3 -c "
import json, sys
r = json.load(open(sys.argv[1]))
$1
json.dump(r, open(sys.argv[2], 'w'))" "$work/valid/validation.json" "$2"
}
edited "r['inputs']['count'] = -5" "$work/negative.json"
expect_exit_2 "/inputs/count: must be at least 1" "$work/out.json" export --gains "$gains" --format json \
  --validation "$work/negative.json" --out "$work/out.json"
edited "r['requirements'][0]['holds'] = False" "$work/contradicted.json"
expect_exit_2 '/verdict: "pass" does not follow from its requirements' "$work/out.json" export --gains "$gains" \
  --format json --validation "$work/contradicted.json" --out "$work/out.json"
# Fields of the wrong type were read by the JSON library and ended with its raw exception (exit 1).
edited "r['format'] = 7" "$work/format_number.json"
expect_exit_2 '/format: must be "quadtune.validation"' "$work/out.json" export --gains "$gains" --format json \
  --validation "$work/format_number.json" --out "$work/out.json"
edited "r['inputs'] = [1, 2]" "$work/inputs_array.json"
expect_exit_2 "/inputs/gain_set/sha256: missing" "$work/out.json" export --gains "$gains" --format json \
  --validation "$work/inputs_array.json" --out "$work/out.json"
edited "r['inputs']['problem']['file'] = 3" "$work/problem_number.json"
"$quadtune" export --gains "$gains" --format json --validation "$work/problem_number.json" --quiet \
  --out "$work/problem_number_out.json" || fail "a record naming its problem by a number was not read as one without"
edited "r['requirements'][0]['metric'] = 5" "$work/metric_number.json"
"$quadtune" export --gains "$gains" --format json --validation "$work/metric_number.json" --quiet \
  --out "$work/metric_number_out.json" || fail "a requirement whose metric is a number stopped the gate"
edited "r['inputs']['count'] = 10**12; r['evidence']['scenarios'] = 10**12" "$work/huge.json"
expect_exit_2 "/inputs/count: must be at most 1e7" "$work/out.json" export --gains "$gains" --format json \
  --validation "$work/huge.json" --out "$work/out.json"
edited "r['evidence']['failed_scenarios'] = 5" "$work/more_failed.json"
expect_exit_2 "/evidence/failed_scenarios: must lie in [/crashed_scenarios, /inputs/count]" "$work/out.json" export \
  --gains "$gains" --format json --validation "$work/more_failed.json" --out "$work/out.json"
edited "r['crashed_scenarios'] = 5" "$work/crashes.json"
expect_exit_2 "/crashed_scenarios: must be a whole number in [0, /inputs/count]" "$work/out.json" export \
  --gains "$gains" --format json --validation "$work/crashes.json" --out "$work/out.json"
# A failing record: the same gains judged against a requirement they cannot meet.
cat > "$work/impossible.json" <<'JSON'
{"format": "quadtune.requirements", "version": 1, "name": "impossible", "description": "nothing flies this well",
 "requirements": [{"metric": "rms_error.z", "percentile": 50, "max": 1e-9}]}
JSON
"$quadtune" validate --problem "$problem" --gains "$gains" --count 2 --requirements "$work/impossible.json" \
  --no-figures --quiet --out "$work/failing" > /dev/null 2>&1
[ $? -eq 1 ] || fail "validate against an impossible requirement did not fail (exit 1)"
expect_exit_2 'records the verdict "fail"' "$work/out.json" export --gains "$gains" --format json \
  --validation "$work/failing/validation.json" --out "$work/out.json"
grep -qF "quadtune robust" "$work/stderr" || fail "a failing verdict's refusal does not point to the robust workflow"
! grep -qF "run \`quadtune validate" "$work/stderr" || fail "a failing verdict's refusal says to validate again"
# The header is C++17, not C: the old name is refused with the new one.
expect_exit_2 "c-header is now cpp-header: the header is C++17" "$work/out.json" export --gains "$gains" \
  --format c-header --force --out "$work/out.json"
expect_exit_2 "--scalar: applies to --format cpp-header only" "$work/out.json" export --gains "$gains" --format json \
  --scalar float --validation "$work/valid/validation.json" --out "$work/out.json"
expect_exit_2 "--snap: a pid gain set has no exponent" "$work/out.json" export --gains "$src/problems/gainsets/paper_pid.json" \
  --format json --snap --force --out "$work/out.json"
# The header's namespace: std, a keyword (passed on to the writer, which failed with exit 1) or a
# name reserved to the implementation are refused by name.
for bad in std class requires _gains a__b std2 posix; do
  expect_exit_2 "--namespace: \"$bad\" must be a C++ identifier" "$work/ns.hpp" export --gains "$other" \
    --format cpp-header --force --namespace "$bad" --out "$work/ns.hpp"
done
# --force overwrites a file, never a device, a FIFO or the gain set it exports (it was renamed over:
# as root, /dev/null. A device of the test's own, where it may make one, so that old code run
# here breaks nothing).
if mknod "$work/null" c 1 3 2> /dev/null; then
  expect_exit_2 "--out: $work/null is a special file" - export --gains "$other" --format json --force --out "$work/null"
  [ -c "$work/null" ] || fail "export --force replaced a device"
fi
mkfifo "$work/fifo"
expect_exit_2 "--out: $work/fifo is a special file" - export --gains "$other" --format json --force --out "$work/fifo"
[ -p "$work/fifo" ] || fail "export --force replaced a FIFO"
expect_exit_2 "--out: $work/other_gains.json is an input of this run" - export --gains "$other" --format json --force \
  --out "$work/other_gains.json"
cmp -s "$other" "$work/other_copy.json" || fail "export --force overwrote the gain set it exports"
echo x > "$work/plain"
expect_exit_2 "--out: $work/plain/g.json: $work/plain is not a directory" - export --gains "$other" --format json \
  --force --out "$work/plain/g.json"

# Passing record: JSON, header and ROS 2 parameters.
"$quadtune" export --gains "$gains" --format json --validation "$work/valid/validation.json" --problem "$problem" \
  --out "$work/out.json" 2> "$work/report.txt" || fail "export with a passing record failed: $(cat "$work/report.txt")"
grep -q "cost .*%" "$work/report.txt" || fail "the odd-ratio report prices no ratio: $(cat "$work/report.txt")"
expect_exit_2 "exists; give --force" - export --gains "$gains" --format json --validation "$work/valid/validation.json" \
  --out "$work/out.json"
"$quadtune" export --gains "$gains" --format ros2-params --validation "$work/valid/validation.json" --quiet \
  --out "$work/params.yaml" || fail "ROS 2 export failed"
"$quadtune" export --gains "$gains" --format cpp-header --scalar float --validation "$work/valid/validation.json" --quiet \
  --out "$work/gains.hpp" || fail "header export failed"
grep -qF "evidence: 0 of 4 scenarios failed: a scenario fails with probability at most 0.527 at 95 % confidence" \
  "$work/gains.hpp" || fail "the header's opening comment does not state the evidence"
"$quadtune" export --gains "$other" --format json --force --quiet --out "$work/forced.json" || fail "--force did not pass the gate"
"$quadtune" export --gains "$gains" --format json --snap --validation "$work/valid/validation.json" --problem "$problem" \
  --quiet --out "$work/snapped.json" || fail "--snap export failed"
"$quadtune" simulate --problem "$problem" --gains "$work/out.json" --no-figures --out "$work/flown" > /dev/null 2>&1 ||
  fail "the exported JSON does not fly"

/usr/bin/python3 - "$work" "$gains" <<'PY' || fail "exported files check failed"
import hashlib, json, sys, yaml
from fractions import Fraction
work, gains = sys.argv[1:]
source = json.load(open(gains))
out = json.load(open(f"{work}/out.json"))
record = out["provenance"].pop("export")
assert out == source, "the JSON export changed more than provenance.export"
assert record["gain_set_sha256"] == hashlib.sha256(open(gains, "rb").read()).hexdigest(), "gain-set SHA-256"
assert record["validation"]["verdict"] == "pass" and not record["forced"] and not record["snapped"], record
assert record["validation"]["sha256"] == hashlib.sha256(open(f"{work}/valid/validation.json", "rb").read()).hexdigest()
evidence = record["validation"]["evidence"]
assert evidence["failed_scenarios"] == 0 and evidence["required_by"] == "the record's requirement", evidence
assert evidence["required_bound"] == 0.6 and abs(evidence["failure_probability_bound"] - (1 - 0.05 ** 0.25)) < 1e-12, evidence
forced = json.load(open(f"{work}/forced.json"))["provenance"]["export"]
assert forced["forced"] and forced["validation"]["verdict"] == "none", forced
params = yaml.safe_load(open(f"{work}/params.yaml"))
p = params["quadtune_controller"]["ros__parameters"]
for ch, gains_of in source["channels"].items():
    for name, value in gains_of.items():
        assert p["channels"][ch][name] == value and type(p["channels"][ch][name]) is type(value), (ch, name)
assert p["nominal_vehicle"]["inertia_kgm2"] == source["nominal_vehicle"]["inertia_kgm2"]
assert p["provenance"]["export"]["validation"]["verdict"] == "pass"
assert "tuning" not in p["provenance"], "ROS 2 parameters cannot be null"
snapped = json.load(open(f"{work}/snapped.json"))
assert snapped["provenance"]["export"]["snapped"]
for ch, g in snapped["channels"].items():
    r = Fraction(g["exponent"]).limit_denominator(99)
    assert r.numerator % 2 == 1 and r.denominator % 2 == 1 and float(r) == g["exponent"], (ch, g["exponent"])
    assert abs(g["exponent"] - source["channels"][ch]["exponent"]) < 0.02, (ch, g["exponent"])
header = open(f"{work}/gains.hpp").read()
assert "using Scalar = float;" in header and "validation: pass over 4 scenarios" in header, header[:600]
PY
echo "cli_export: ok"
