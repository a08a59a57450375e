#!/usr/bin/env bash
# quadtune compare from the outside, on problems/paper_compare.json shortened to 2 s flights, one
# training scenario and a small pipeline: the table has a row per controller and both readings,
# every controller got the same budget (the problem's stages) and used no more, the numbers in
# comparison.json are those of quadtune validate on each tuned gain set alone, and bad input exits
# 2, names the file, the field and the rule, and writes nothing.
source "$(dirname "$0")/cli_support.sh"

problem="$work/problem.json"
shortened_problem "$src/problems/paper_compare.json" "$problem" '
p["flight"]["duration_s"] = 2.0
p["tuning"]["training_scenarios"]["count"] = 1
stages = p["tuning"]["optimizer"]["stages"]
stages[0]["max_evaluations"] = 10
stages[1]["max_evaluations"] = 4
stages[2]["max_iterations"] = 2'
out="$work/cmp"
"$quadtune" compare --problem "$problem" --count 4 --threads 2 --out "$out" --quiet || fail "compare failed"
for f in comparison.json comparison.md comparison.csv error_distributions.png flights.png; do
  [ -s "$out/$f" ] || fail "compare wrote no $f"
done
for c in nntsmc smc annc pid; do
  "$quadtune" validate --problem "$problem" --gains "$out/$c/gains.json" --count 4 --threads 1 --no-figures --quiet \
    --out "$work/validate_$c" > /dev/null
  [ $? -le 1 ] || fail "validate of the tuned $c failed"
done

/usr/bin/python3 - "$out" "$work" <<'PY' || fail "the comparison's content is wrong (above)"
import csv, json, math, sys
out, work = sys.argv[1:]
j = json.load(open(out + "/comparison.json"))
names = [c["controller"] for c in j["controllers"]]
assert names == ["nntsmc", "smc", "annc", "pid"], names
# Same budget for all: the problem's stages, 10 + 4 NLopt evaluations and 2 Ceres iterations.
budgets = {json.dumps(c["budget"]) for c in j["controllers"]}
assert budgets == {json.dumps({"nlopt_evaluations": 14, "ceres_iterations": 2})}, budgets
assert [s.get("max_evaluations", s.get("max_iterations")) for s in j["fairness"]["pipeline"]] == [10, 4, 2], j["fairness"]
for c in j["controllers"]:
    st = c["stage_evaluations"]
    assert len(st) == 3 and st[0] <= 10 and st[1] <= 4, (c["controller"], st)
    assert c["evaluations_used"] == 1 + sum(st), (c["controller"], c["evaluations_used"], st)
    assert c["tune_wall_s"] > 0 and c["validate_wall_s"] > 0
    assert isinstance(c["gains_at_bounds"], list)
assert j["fairness"]["normalisers"].startswith("shared"), j["fairness"]
assert j["window_start_s"] == 1.0
# The table: a header, a rule and one row per controller; the paper's numbers beside ours.
md = open(out + "/comparison.md").read().splitlines()
header = [l for l in md if l.startswith("| controller | tracking error")]
assert len(header) == 1, md
i = md.index(header[0])
rows = md[i + 2:i + 6]
assert [r.split("|")[1].strip() for r in rows] == names, rows
ncols = header[0].count(" | ")
for r in rows:
    assert r.replace("\\|", "").count(" | ") == ncols, r
assert "| 0.05 | 1.2 | High |" in rows[0] and "| 0.12 | 1.8 | Medium |" in rows[1] and "| 0.08 | 1.5 | Medium |" in rows[2], rows
assert any(l.startswith("| nntsmc/smc |") for l in md) and any(l.startswith("| nntsmc/annc |") for l in md)
table = list(csv.DictReader(open(out + "/comparison.csv")))
assert [(r["controller"], r["reading"]) for r in table] == [(n, w) for n in names for w in ("whole", "window")], table
# The numbers are those of validate on each tuned gain set alone.
for c in j["controllers"]:
    v = json.load(open(work + "/validate_" + c["controller"] + "/validation.json"))
    assert [r["value"] for r in c["requirements"]] == [r["value"] for r in v["requirements"]], c["controller"]
    assert [r["holds"] for r in c["requirements"]] == [r["holds"] for r in v["requirements"]], c["controller"]
    assert c["robustness"]["verdict"] == v["verdict"], (c["controller"], v["verdict"])
    for metric, agg in c["aggregates"].items():
        for k in ("mean", "p95", "worst"):
            assert agg[k] == v["aggregates"][metric][k], (c["controller"], metric, k, agg[k], v["aggregates"][metric][k])
    scen = json.load(open(work + "/validate_" + c["controller"] + "/scenarios.json"))["scenarios"]
    per = []
    for s in scen:
        m = s["metrics"]
        if m["crashed"]:
            per.append(None)
            continue
        ch = m["channels"]
        per.append(math.sqrt(sum(ch[n]["rms_error"] ** 2 for n in ("z", "roll", "pitch", "yaw")) / 4.0))
    ours = c["tracking_error_per_scenario"]["whole"]
    assert len(ours) == len(per) == 4
    for a, b in zip(ours, per):
        assert (a is None) == (b is None) and (a is None or abs(a - b) <= 1e-14 * b), (c["controller"], a, b)
    flown = [x for x in per if x is not None]
    assert abs(c["whole_flight"]["tracking_error"]["mean"] - sum(flown) / len(flown)) <= 1e-14 * max(flown)
    assert c["whole_flight"]["tracking_error"]["worst"] == max(ours[i] for i in range(4) if ours[i] is not None)
    effort = sum(s["metrics"]["control_effort_rms"]["u_z_N"] for s in scen if not s["metrics"]["crashed"]) / len(flown)
    assert abs(c["whole_flight"]["effort_u_z_minus_hover_N"] - effort) <= 1e-14 * effort
    # Both readings: the window leaves out the first second, so its numbers differ from the whole flight's.
    assert c["window"]["tracking_error"]["mean"] != c["whole_flight"]["tracking_error"]["mean"]
    assert c["window"]["effort_above_feedforward"]["u_z_N"] > 0
    # Pass rate from validate's scenarios: every requirement's metric within its bound on that flight.
    def value(m, name):
        if name.startswith("rms_error."):
            return m["channels"][name.split(".")[1]]["rms_error"]
        return m[name]
    bounds = [(r["metric"], r["max"]) for r in v["requirements"]
              if r["metric"] != "crashed_scenarios"]
    passed = sum(1 for s in scen if not s["metrics"]["crashed"] and all(value(s["metrics"], n) <= b for n, b in bounds))
    assert c["robustness"]["pass_rate"] == passed / 4, (c["controller"], c["robustness"]["pass_rate"], passed)
print("comparison content: ok")
PY

# --seed and --max-evaluations override the problem's for every controller alike.
"$quadtune" compare --problem "$problem" --controllers nntsmc,smc --count 2 --threads 2 --seed 3 --max-evaluations 6 \
  --no-figures --out "$work/cmp_overrides" --quiet || fail "compare with --seed and --max-evaluations failed"
/usr/bin/python3 - "$work/cmp_overrides" <<'PY' || fail "the overrides did not reach every controller (above)"
import json, sys
j = json.load(open(sys.argv[1] + "/comparison.json"))
assert [s.get("max_evaluations", s.get("max_iterations")) for s in j["fairness"]["pipeline"]] == [6, 6, 2], j["fairness"]
for c in j["controllers"]:
    assert c["budget"] == {"nlopt_evaluations": 12, "ceres_iterations": 2}, c["budget"]
    g = json.load(open(sys.argv[1] + "/" + c["controller"] + "/gains.json"))
    assert g["provenance"]["tuning"]["seed"] == 3, g["provenance"]["tuning"]
print("compare overrides: ok")
PY

# Bad input: exit 2, the file, the field and the rule named, nothing written.
rejected="$work/rejected"
expect_exit_2 "--controllers: \"lqr\" is not in the comparison of $problem: one of nntsmc, smc, annc, pid" "$rejected" \
  compare --problem "$problem" --controllers nntsmc,lqr --out "$rejected"
expect_exit_2 "--count: value 0 is out of range" "$rejected" compare --problem "$problem" --count 0 --out "$rejected"
expect_exit_2 "--count: value -2 is out of range" "$rejected" compare --problem "$problem" --count -2 --out "$rejected"
expect_exit_2 "--max-evaluations: value 0 is out of range" "$rejected" compare --problem "$problem" --max-evaluations 0 \
  --out "$rejected"
expect_exit_2 "--seed" "$rejected" compare --problem "$problem" --seed -1 --out "$rejected"
bad() {  # <name> <python statement on p> : writes $work/<name>.json
  /usr/bin/python3 - "$problem" "$work/$1.json" "$2" <<'PY'
import json, sys
p = json.load(open(sys.argv[1]))
exec(sys.argv[3])
json.dump(p, open(sys.argv[2], "w"), indent=2)
PY
}
bad twice 'p["comparison"]["controllers"][1] = p["comparison"]["controllers"][0]'
expect_exit_2 "$work/twice.json: /comparison/controllers/1/gain_set:" "$rejected" compare --problem "$work/twice.json" --out "$rejected"
grep -qF "is already in the comparison: each controller once" "$work/stderr" || fail "no rule for a controller twice: $(cat "$work/stderr")"
bad own 'p["comparison"]["controllers"][0] = {"gain_set": p["gain_set"], "search_space": p["tuning"]["search_space"]}'
expect_exit_2 "$work/own.json: /comparison/controllers/0/gain_set: controller nntsmc" "$rejected" compare --problem "$work/own.json" --out "$rejected"
bad window 'p["comparison"]["window_start_s"] = 2.0'
expect_exit_2 "$work/window.json: /comparison/window_start_s: value 2 must be below flight.duration_s 2" "$rejected" \
  compare --problem "$work/window.json" --out "$rejected"
bad space 'p["comparison"]["controllers"][0]["search_space"][0]["gain"] = "beta"'
expect_exit_2 "$work/space.json: /comparison/controllers/0/search_space/0/gain: \"beta\" is not a gain of smc" "$rejected" \
  compare --problem "$work/space.json" --out "$rejected"
# An SMC start below its own sufficient condition (docs/controller.md §8.2): on this 2 s flight z_d_ddot = -sin t
# stays <= 0, so K_z > 1 * 1.1 * 0.5 + 1 * 0.1 * 9.8 = 1.53 N.
/usr/bin/python3 - "$src/problems/gainsets/paper_smc.json" "$work/weak_smc.json" <<'PY'
import json, sys
g = json.load(open(sys.argv[1]))
g["channels"]["z"]["K"] = 1.0
json.dump(g, open(sys.argv[2], "w"), indent=2)
PY
bad weak 'p["comparison"]["controllers"][0]["gain_set"] = "'"$work/weak_smc.json"'"'
expect_exit_2 "$work/weak.json: /comparison/controllers/0/gain_set: $work/weak_smc.json: /channels/z/K: the switching gain 1 is not above 1.53 = 1 (1 + 0.1) 0.5 + 1 0.1 9.8 =" \
  "$rejected" compare --problem "$work/weak.json" --out "$rejected"
bad norm 'p["tuning"]["cost"]["normalisers"]["chatter"] = -1'
expect_exit_2 "$work/norm.json: /tuning/cost/normalisers/chatter:" "$rejected" compare --problem "$work/norm.json" --out "$rejected"
bad nocmp 'del p["comparison"]'
expect_exit_2 "$work/nocmp.json: /comparison: missing" "$rejected" compare --problem "$work/nocmp.json" --out "$rejected"
echo "cli_compare: ok"
