#!/usr/bin/env bash
# Ctrl-C and --resume from the outside (docs/commands.md §2.1): SIGINT or SIGTERM
# during a tune's search ends it with 130 or 143, gains.json holds the best point so far marked
# incomplete, history.csv the evaluations made, and no temporary is left; `tune --resume DIR` then
# ends on the very bytes of an uninterrupted run (gains.json with cmp, history.csv but for its
# wall_s column), whether the search was stopped in an NLopt or in the Ceres stage; a journal of
# another run is refused; a signal after the search (during the figures, or with --no-figures)
# keeps the complete search; a signal during validate writes nothing.
source "$(dirname "$0")/cli_support.sh"

# The paper's problem, shortened to 3 s and 3 training scenarios, a Ceres stage of 8 iterations.
problem="$work/problem.json"
shortened_problem "$src/problems/paper.json" "$problem" '
p["flight"]["duration_s"] = 3.0
p["tuning"]["training_scenarios"]["count"] = 3
p["tuning"]["optimizer"]["stages"][-1]["max_iterations"] = 8
p["tuning"]["optimizer"]["stages"][-1]["function_tolerance"] = 1e-14'
common=(tune --problem "$problem" --max-evaluations 20 --no-figures --threads 1)
history() { cut -d, -f1-3,5- "$1/history.csv"; }  # without wall_s, the only field timing changes
# records <journal> <kind>: how many whole records of that kind (0 NLopt, 1 Ceres, all) it holds.
records() {
  /usr/bin/python3 - "$1" "$2" <<'PY'
import struct, sys
try:
    b = open(sys.argv[1], "rb").read()
except OSError:
    print(0); sys.exit()
at = b.find(b"\n", b.find(b"\n") + 1) + 1
n = 0
while at > 0 and at + 5 <= len(b) and b[at:at + 1] == b"R":
    (length,) = struct.unpack("<I", b[at + 1:at + 5])
    if at + 5 + length + 8 > len(b): break
    if sys.argv[2] == "all" or b[at + 5] == int(sys.argv[2]): n += 1
    at += 5 + length + 8
print(n)
PY
}
no_temporaries() {
  local left
  left=$(find "$work" -name '*.tmp*' -o -name '.*.old.*')
  [ -z "$left" ] || fail "temporaries left behind ($1): $left"
}
# interrupt <out> <signal> <kind> <count> <args...>: starts quadtune in the background, sends
# <signal> once its journal holds <count> records of <kind>; sets $status.
interrupt() {
  local out=$1 signal=$2 kind=$3 count=$4
  shift 4
  "$quadtune" "$@" --out "$out" > "$work/stdout" 2> "$work/stderr" &
  local pid=$! base
  base=$(basename "$out")
  for _ in $(seq 1 1200); do
    [ "$(records "$(dirname "$out")/.$base.tmp.$pid/tuning_journal.bin" "$kind")" -ge "$count" ] && break
    kill -0 "$pid" 2> /dev/null || break
    sleep 0.05
  done
  kill -s "$signal" "$pid" 2> /dev/null || fail "the run ended before the signal: make it longer"
  wait "$pid"
  status=$?
}

"$quadtune" "${common[@]}" --quiet --out "$work/full" || fail "the uninterrupted tune failed"
rows=$(history "$work/full" | wc -l)
[ "$rows" -gt 50 ] || fail "the uninterrupted tune is too short to interrupt: $rows rows"
grep -q '"stop_reason": "CONVERGENCE\|"stop_reason": "NO_CONVERGENCE' "$work/full/report.json" ||
  fail "the Ceres stage ended before its iterations: $(grep stop_reason "$work/full/report.json")"

# SIGINT in the first NLopt stage.
interrupt "$work/int" INT 0 5 "${common[@]}"
[ "$status" -eq 130 ] || fail "SIGINT: exit status $status, not 130: $(cat "$work/stderr")"
no_temporaries "SIGINT in NLopt"
[ -s "$work/int/gains.json" ] || fail "an interrupted tune wrote no gains.json"
grep -q '"incomplete": true' "$work/int/gains.json" || fail "the interrupted gains.json is not marked incomplete"
grep -q '"stop_reason": "INTERRUPTED"' "$work/int/gains.json" || fail "the interrupted gains.json has no stop reason"
grep -q '"NOT_RUN' "$work/int/report.json" || fail "report.json does not say which stages did not run"
grep -qF "resume" "$work/stderr" || fail "the interrupted tune does not say how to resume: $(cat "$work/stderr")"
kept=$(history "$work/int" | wc -l)
[ "$kept" -ge 6 ] && [ "$kept" -lt "$rows" ] || fail "history.csv of the interrupted run has $kept rows (full: $rows)"
[ "$(history "$work/int")" = "$(history "$work/full" | head -n "$kept")" ] ||
  fail "the interrupted history is not the start of the uninterrupted one"
# A journal of another run (another seed) is refused, and the directory stays as it was.
cp -r "$work/int" "$work/int_copy"
expect_exit_2 "the options (--seed, --algorithm, --max-evaluations, --max-time or the stages) differs" - \
  "${common[@]}" --resume "$work/int" --seed 99
diff -r "$work/int" "$work/int_copy" > /dev/null || fail "a refused --resume changed the directory"
expect_exit_2 "cannot read the tuning journal" "$work/none" "${common[@]}" --resume "$work/full/before"
"$quadtune" "${common[@]}" --quiet --resume "$work/int" || fail "tune --resume failed"
cmp "$work/full/gains.json" "$work/int/gains.json" || fail "the resumed gains.json differs from the uninterrupted one"
[ "$(history "$work/full")" = "$(history "$work/int")" ] || fail "the resumed history differs"
grep -q '"replayed_evaluations": '"$((kept - 1))," "$work/int/report.json" || fail "report.json does not count the replayed evaluations"
no_temporaries "resume"

# SIGTERM in the Ceres stage, resumed into another directory.
interrupt "$work/term" TERM 1 2 "${common[@]}"
[ "$status" -eq 143 ] || fail "SIGTERM: exit status $status, not 143: $(cat "$work/stderr")"
no_temporaries "SIGTERM in Ceres"
grep -q '"incomplete": true' "$work/term/gains.json" || fail "the gains.json of SIGTERM is not marked incomplete"
grep -q '"stop_reason": "INTERRUPTED"' "$work/term/report.json" || fail "the Ceres stage does not report INTERRUPTED"
"$quadtune" "${common[@]}" --quiet --resume "$work/term" --out "$work/term_resumed" || fail "tune --resume --out failed"
cmp "$work/full/gains.json" "$work/term_resumed/gains.json" || fail "gains.json resumed from the Ceres stage differs"
[ "$(history "$work/full")" = "$(history "$work/term_resumed")" ] || fail "the history resumed from Ceres differs"

# A signal after the search with --no-figures (during the sensitivity, once the journal holds every
# evaluation): the complete search is written and the exit status says the signal came (it was 0).
interrupt "$work/late" INT all "$((rows - 1))" "${common[@]}" --resume "$work/term"
[ "$status" -eq 130 ] || fail "SIGINT after the search: exit status $status, not 130: $(cat "$work/stderr")"
no_temporaries "SIGINT after the search"
cmp "$work/full/gains.json" "$work/late/gains.json" || fail "a signal after the search changed gains.json"
grep -q '"incomplete": false' "$work/late/report.json" || fail "report.json does not record the late signal"

# A signal during the figures: the search is complete (the same gains), the figures are not kept.
"$quadtune" tune --problem "$problem" --max-evaluations 20 --threads 1 --out "$work/fig" > "$work/stdout" 2> "$work/stderr" &
pid=$!
for _ in $(seq 1 30000); do  # up to 10 min: the search comes first (minutes under the sanitizers)
  [ -e "$work/.fig.tmp.$pid/history.csv" ] && break
  kill -0 "$pid" 2> /dev/null || break
  sleep 0.02
done
kill -INT "$pid" 2> /dev/null || fail "the tune ended before its figures were interrupted"
wait "$pid"
status=$?
[ "$status" -eq 130 ] || fail "SIGINT during the figures: exit status $status, not 130: $(cat "$work/stderr")"
no_temporaries "SIGINT during the figures"
cmp "$work/full/gains.json" "$work/fig/gains.json" || fail "a signal during the figures changed gains.json"
[ ! -e "$work/fig/after" ] || fail "half-drawn figures were kept"
grep -q '"figures": "not drawn"' "$work/fig/report.json" || fail "report.json does not say the figures were not drawn"

# validate: a signal stops the flying; nothing is written, the place stays empty.
interrupt_validate() {
  "$quadtune" validate --problem "$problem" --gains "$work/full/gains.json" --set "$src/problems/disturbances/moderate.json" \
    --threads 1 --out "$work/val" > "$work/stdout" 2> "$work/stderr" &
  local pid=$!
  for _ in $(seq 1 600); do
    [ -d "$work/.val.tmp.$pid" ] && break
    sleep 0.02
  done
  sleep 0.5
  kill -INT "$pid" 2> /dev/null || fail "validate ended before the signal"
  wait "$pid"
  status=$?
}
interrupt_validate
[ "$status" -eq 130 ] || fail "SIGINT during validate: exit status $status, not 130: $(cat "$work/stderr")"
[ ! -e "$work/val" ] || fail "an interrupted validate wrote $work/val"
no_temporaries "validate"
echo "cli_interrupt: ok"
