#!/usr/bin/env bash
# The bench commands' command lines (bench/bench_args.hpp): --help prints the usage and exits 0; a
# count that is not a whole number in range, an unknown option and a missing file each exit with
# status 2 and a message naming the argument, before any tuning starts.
#   test_bench_args.sh ROBUST_TUNE SOURCE_DIR OPTIMIZER_RACE COMPARE_SE3
source "$(dirname "$0")/cli_support.sh"
robust_tune=$1
optimizer_race=$3
compare_se3=$4

for tool in "$robust_tune" "$optimizer_race" "$compare_se3"; do
  "$tool" --help > "$work/help" 2>&1 || fail "$tool --help exited $?"
  grep -q "^usage: $(basename "$tool") " "$work/help" || fail "$tool --help printed no usage: $(cat "$work/help")"
done

quadtune=$robust_tune  # expect_exit_2 runs $quadtune
expect_exit_2 'threads: "two" is not a whole number in [1, 1024]' - two
expect_exit_2 'training scenarios: "3x" is not a whole number in [1, 100000]' - 2 2 3x
expect_exit_2 'training scenarios: "0" is not a whole number in [1, 100000]' - 2 0
expect_exit_2 '--held-out: "0" is not a whole number in [1, 100000]' - --held-out=0 2 2
expect_exit_2 '--line-search: "cubics" is none of cubic, quadratic, bisection' - --line-search=cubics
expect_exit_2 '--bogus: not an option, or one out of order' - --bogus 2 2
expect_exit_2 '--problem=x.json: not an option, or one out of order' - --held-out=4 --problem=x.json
expect_exit_2 "$work/none.json" - --problem="$work/none.json" 2 2

quadtune=$optimizer_race
expect_exit_2 'threads: "2.5" is not a whole number in [1, 1024]' - "$src/problems/paper.json" 2.5
expect_exit_2 'at most two arguments' - "$src/problems/paper.json" 2 3
expect_exit_2 "$work/none.json" - "$work/none.json"

quadtune=$compare_se3
expect_exit_2 'a problem and at least one LABEL=GAINS.json' - "$src/problems/paper.json"
expect_exit_2 'results/paper/gains.json: expected LABEL=GAINS.json' - "$src/problems/paper.json" \
  "$src/results/paper/gains.json"
echo "ok"
