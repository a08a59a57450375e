#!/usr/bin/env bash
# quadtune tune from the outside: the tuned gains and the whole evaluation history are the same
# bytes on 1 or 2 threads and on 1, 2 or 3 MPI ranks (with 3 training scenarios: shares of 2 and 1,
# and of 1 each), a stage's time budget stops every rank at the same evaluation, and bad input under
# mpirun exits 2 and writes nothing. The same bytes at 20 searched gains, whose Jet Jacobian is
# taken in 16-column blocks (1 process against 2 ranks). A Ceres stage whose Jet Jacobian overflows (the
# SMC of paper_compare.json on 2 s flights: its derivatives pass 1e300 and become NaN) ends that
# stage deliberately, counted in report.json, without Ceres' log of the block.
source "$(dirname "$0")/cli_support.sh"

# The paper's problem, shortened to 3 s and 3 training scenarios (paths made absolute).
problem="$work/problem.json"
shortened_problem "$src/problems/paper.json" "$problem" '
p["flight"]["duration_s"] = 3.0
p["tuning"]["training_scenarios"]["count"] = 3'
common=(tune --problem "$problem" --max-evaluations 8 --no-figures --quiet)
# history.csv without its wall_s column (the 4th): the only field that depends on timing.
history() { cut -d, -f1-3,5- "$1/history.csv"; }
same_tuning() {  # <reference dir> <dir> <what>
  [ -s "$2/gains.json" ] || fail "$3 wrote no gains.json"
  cmp -s "$1/gains.json" "$2/gains.json" || fail "gains.json differs: $3"
  [ "$(history "$1")" = "$(history "$2")" ] || fail "history.csv differs: $3"
}

"$quadtune" "${common[@]}" --threads 1 --out "$work/t1" || fail "tune on 1 thread failed"
[ "$(history "$work/t1" | wc -l)" -gt 20 ] || fail "the history is too short to compare: $(history "$work/t1" | wc -l) rows"
"$quadtune" "${common[@]}" --threads 2 --out "$work/t2" || fail "tune on 2 threads failed"
same_tuning "$work/t1" "$work/t2" "1 and 2 threads"

command -v mpirun > /dev/null || fail "mpirun is missing: scripts/setup.sh installs openmpi-bin"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
for ranks in 2 3; do
  timeout 300 mpirun -n "$ranks" "$quadtune" "${common[@]}" --threads 1 --out "$work/mpi$ranks" > "$work/mpi.log" 2>&1 ||
    fail "mpirun -n $ranks quadtune tune failed or hung: $(tail -5 "$work/mpi.log")"
  same_tuning "$work/t1" "$work/mpi$ranks" "one process and $ranks MPI ranks"
done

# Beyond 16 searched gains the Jet Jacobian is taken in 16-column blocks (tune/jet_cost.hpp): 20
# untied gains (a 16-wide and a 4-wide flight), LD_LBFGS alone, the same bytes on one process and on
# 2 MPI ranks (shares of 2 and 1).
blocks_problem="$work/blocks.json"
shortened_problem "$src/problems/paper.json" "$blocks_problem" '
p["flight"]["duration_s"] = 1.0
p["tuning"]["training_scenarios"]["count"] = 3
g = json.load(open(p["gain_set"]))["channels"]
names = ["beta", "Gamma", "sigma", "rho", "lambda"]
p["tuning"]["search_space"] = [{"gain": n, "channels": [c], "bounds": [g[c][n] / 2, g[c][n] * 2], "scale": "log"}
                               for n in names for c in ["z", "roll", "pitch", "yaw"]]
p["tuning"]["optimizer"]["stages"] = [s for s in p["tuning"]["optimizer"]["stages"] if s.get("algorithm") == "LD_LBFGS"]'
blocks=(tune --problem "$blocks_problem" --max-evaluations 6 --no-figures --quiet)
"$quadtune" "${blocks[@]}" --threads 1 --out "$work/b1" || fail "a 20-gain tune failed"
[ "$(head -1 "$work/b1/history.csv" | tr , '\n' | grep -c '\[')" -eq 20 ] || fail "the 20-gain tune's history has not 20 gains"
[ "$(history "$work/b1" | awk -F, 'NR > 1 && $3 == 1' | wc -l)" -ge 2 ] || fail "the 20-gain tune took fewer than 2 gradients"
timeout 300 mpirun -n 2 "$quadtune" "${blocks[@]}" --threads 1 --out "$work/bmpi2" > "$work/mpi.log" 2>&1 ||
  fail "mpirun -n 2 of a 20-gain tune failed or hung: $(tail -5 "$work/mpi.log")"
same_tuning "$work/b1" "$work/bmpi2" "Jacobians in blocks on one process and 2 MPI ranks"

# A time budget that binds: every rank stops at rank 0's verdict, so the job ends (a rank that
# stopped alone would leave the others waiting for it), and the report says why.
timeout 300 mpirun -n 2 "$quadtune" tune --problem "$problem" --max-time 0.2 --no-figures --quiet --threads 1 \
  --out "$work/timed" > "$work/mpi.log" 2>&1 || fail "a time-limited mpirun tune failed or hung: $(tail -5 "$work/mpi.log")"
grep -q '"stop_reason": "MAXTIME_REACHED' "$work/timed/report.json" || fail "no stage reports MAXTIME_REACHED"
# A time budget inside CRS2's initial population, which NLopt does not stop on force_stop: the
# stage ends at the evaluation that ran out of time (one or a few), not after 60 more flights.
"$quadtune" tune --problem "$problem" --algorithm GN_CRS2_LM --max-evaluations 60 --max-time 0.05 --no-figures \
  --quiet --threads 1 --out "$work/crs_timed" || fail "a time-limited CRS2 tune failed"
crs_rows=$(awk -F, '$2 == 1' "$work/crs_timed/history.csv" | wc -l)
[ "$crs_rows" -ge 1 ] && [ "$crs_rows" -lt 30 ] ||
  fail "CRS2's stage flew $crs_rows evaluations after its 0.05 s budget ran out (it must stop at once)"
grep -q '"stop_reason": "MAXTIME_REACHED"' "$work/crs_timed/report.json" || fail "the CRS2 stage's stop reason is not MAXTIME_REACHED"

timeout 300 mpirun -n 2 "$quadtune" tune --problem "$problem" --max-evaluations 0 --out "$work/rejected" > "$work/mpi.log" 2>&1
status=$?
[ "$status" -eq 2 ] || fail "bad input under mpirun exited with $status, not 2"
[ ! -e "$work/rejected" ] || fail "bad input under mpirun wrote $work/rejected"
# Ctrl-C under mpirun reaches mpirun, which sends the ranks SIGTERM and, one second later (Open MPI's
# odls_base_sigkill_timeout), SIGKILL: an evaluation in flight longer than that (hour-long flights)
# left nothing but rank 0's staging directory. Rank 0 now commits it, with the journal of the
# evaluations made, before the SIGKILL: tune --resume continues it. The exit status is mpirun's.
# The SIGKILL comes 4 s after the SIGTERM here (rank 0 commits after half of it): at the default
# second, a suite busy on both cores left the staging directory now and then.
shortened_problem "$src/problems/paper.json" "$work/slow.json" '
p["flight"]["duration_s"] = 3600.0
p["tuning"]["training_scenarios"]["count"] = 2'
"${default_sigint[@]}" timeout 300 mpirun --mca odls_base_sigkill_timeout 4 -n 2 "$quadtune" tune --problem "$work/slow.json" --no-figures --threads 1 --out "$work/killed" \
  > "$work/mpi.log" 2>&1 &
pid=$!
wait_for_staging killed
# timeout hands the SIGINT to its whole process group, as a terminal's Ctrl-C does: every rank gets it
# too. A rank still in MPI_Init has no handler yet and dies of it, so the Ctrl-C comes a second in.
sleep 1
kill -INT "$pid" 2> /dev/null || fail "the hour-long tune under mpirun ended before Ctrl-C"
wait "$pid"
[ "$(head -1 "$work/killed/tuning_journal.bin")" = "quadtune tuning journal v1" ] ||
  fail "Ctrl-C under mpirun kept no journal: $(ls -a "$work" "$work/killed" 2>&1) $(cat "$work/mpi.log")"
grep -qF "quadtune tune --problem $work/slow.json --resume $work/killed" "$work/mpi.log" ||
  fail "Ctrl-C under mpirun does not say how to resume: $(tail -3 "$work/mpi.log")"
! ls -a "$work" | grep -q '\.tmp\.' || fail "Ctrl-C under mpirun left a temporary: $(ls -a "$work")"

# The SMC gain set and search space of paper_compare.json, 2 s flights, one training scenario.
shortened_problem "$src/problems/paper_compare.json" "$work/smc.json" '
smc = next(c for c in p["comparison"]["controllers"] if c["gain_set"].endswith("paper_smc.json"))
p["gain_set"] = smc["gain_set"]
p["tuning"]["search_space"] = smc["search_space"]
del p["comparison"]
p["flight"]["duration_s"] = 2.0
p["tuning"]["training_scenarios"]["count"] = 1
stages = p["tuning"]["optimizer"]["stages"]
stages[0]["max_evaluations"] = 10
stages[1]["max_evaluations"] = 4
stages[2]["max_iterations"] = 2'
"$quadtune" tune --problem "$work/smc.json" --no-figures --quiet --threads 1 --out "$work/smc" 2> "$work/smc.log" ||
  fail "the SMC tune failed: $(tail -3 "$work/smc.log")"
! grep -q "Error in evaluating the ResidualBlock\|Residual and Jacobian evaluation failed" "$work/smc.log" ||
  fail "Ceres logged a non-finite Jacobian: $(grep -m1 -A3 Error "$work/smc.log")"
grep -q '"stop_reason": "NONFINITE_JACOBIAN' "$work/smc/report.json" || fail "the Ceres stage does not say its Jacobian was not finite"
grep -q '"nonfinite_jacobians": [1-9]' "$work/smc/report.json" || fail "report.json does not count the non-finite Jacobians"
echo "cli_tune: ok"
