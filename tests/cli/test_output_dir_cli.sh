#!/usr/bin/env bash
# The output directory of tune, validate, merge and compare (docs/formats.md §0.1), from the
# outside: checked before any work (exit 2, the message names the path and the rule, nothing
# written); an existing non-empty directory is replaced only with --force, and then whole (no file
# of the old run survives); a FIFO, a device, a regular file or a symbolic link to one is refused;
# a problem name "." or ".." (used as a path component of results/<name>) is refused by the loader.
source "$(dirname "$0")/cli_support.sh"

problem="$work/problem.json"
shortened_problem "$src/problems/paper.json" "$problem" '
p["flight"]["duration_s"] = 2.0
p["tuning"]["training_scenarios"]["count"] = 1
p["tuning"]["optimizer"]["stages"][-1]["max_iterations"] = 2'
tune=(tune --problem "$problem" --max-evaluations 3 --no-figures --threads 1)

# expect_refused <fragment> <arguments...>: exit 2, <fragment> on stderr, and no work done first
# (tune's banner "training scenarios" is printed when the search starts).
expect_refused() {
  local fragment=$1
  shift
  "$quadtune" "$@" > "$work/stdout" 2> "$work/stderr"
  local status=$?
  [ "$status" -eq 2 ] || fail "expected exit status 2, got $status for: $* ($(cat "$work/stderr"))"
  grep -qF -- "$fragment" "$work/stderr" || fail "stderr lacks '$fragment': $(cat "$work/stderr")"
  ! grep -q "training scenarios" "$work/stderr" || fail "work was done before the refusal of: $*"
  ! ls -a "$work" | grep -q '\.tmp\.' || fail "a refused run left a temporary: $(ls -a "$work")"
}

# Not writable: a path under a regular file.
echo x > "$work/plain"
expect_refused "$work/plain/sub: $work/plain is not a directory" "${tune[@]}" --out "$work/plain/sub"
expect_refused "is a file (or a link to one), not a directory" "${tune[@]}" --out "$work/plain"
# Special files, and links to them.
expect_refused "/dev/null is a special file" "${tune[@]}" --out /dev/null
mkfifo "$work/fifo"
expect_refused "$work/fifo is a special file" "${tune[@]}" --out "$work/fifo"
ln -s "$work/fifo" "$work/fifo_link"
expect_refused "$work/fifo_link is a special file (FIFO, device or socket) or a link to one" "${tune[@]}" --out "$work/fifo_link"
ln -s "$work/nowhere" "$work/dangling"
expect_refused "is a symbolic link to nothing" "${tune[@]}" --out "$work/dangling"
expect_refused "must name a directory of its own" "${tune[@]}" --out .
expect_refused "must name a directory of its own" "${tune[@]}" --out "$work/.."

# A non-empty directory: refused without --force, untouched.
mkdir "$work/old"
echo stale > "$work/old/stale.txt"
expect_refused "$work/old exists and is not empty: give --force to replace it" "${tune[@]}" --out "$work/old"
[ "$(ls "$work/old")" = stale.txt ] || fail "a refused run changed $work/old: $(ls "$work/old")"
expect_refused "exists and is not empty: give --force" validate --problem "$problem" --count 1 --no-figures --out "$work/old"
# An empty one is used as it is; --force replaces the whole of a non-empty one.
mkdir "$work/empty"
"$quadtune" "${tune[@]}" --quiet --out "$work/empty" || fail "tune into an empty directory failed"
[ -s "$work/empty/gains.json" ] || fail "tune into an empty directory wrote no gains.json"
"$quadtune" "${tune[@]}" --quiet --force --out "$work/old" || fail "tune --force failed"
[ -s "$work/old/gains.json" ] || fail "tune --force wrote no gains.json"
[ ! -e "$work/old/stale.txt" ] || fail "a file of the old run survived tune --force"
cmp -s "$work/old/gains.json" "$work/empty/gains.json" || fail "tune --force wrote other gains"
# Through a symbolic link to a directory: the directory is replaced, the link stays.
ln -s "$work/old" "$work/old_link"
"$quadtune" validate --problem "$problem" --count 1 --no-figures --quiet --force --out "$work/old_link"
[ $? -le 1 ] || fail "validate --force through a link failed"
[ -L "$work/old_link" ] || fail "the link was replaced"
[ -s "$work/old/validation.json" ] && [ ! -e "$work/old/gains.json" ] || fail "validate --force did not replace the linked directory whole"
! ls -a "$work" | grep -q '\.tmp\.\|\.old\.' || fail "a temporary survived: $(ls -a "$work")"

# A shard file is not overwritten without --force; the directory of shards may hold others.
"$quadtune" validate --problem "$problem" --count 2 --no-figures --quiet --shard 1/2 --out "$work/shards"
expect_refused "shard-1-of-2.json exists; give --force" validate --problem "$problem" --count 2 --shard 1/2 --out "$work/shards"
"$quadtune" validate --problem "$problem" --count 2 --no-figures --quiet --shard 2/2 --out "$work/shards" ||
  fail "a second shard into the shards' directory failed"
"$quadtune" validate --problem "$problem" --count 2 --no-figures --quiet --shard 1/2 --force --out "$work/shards" ||
  fail "validate --shard --force failed"
"$quadtune" merge "$work"/shards/shard-*-of-2.json --no-figures --quiet --out "$work/merged"
[ $? -le 1 ] || fail "merge failed"
expect_refused "$work/merged exists and is not empty: give --force" merge "$work"/shards/shard-*-of-2.json --out "$work/merged"

# compare checks its --out before it tunes anything.
expect_refused "$work/old exists and is not empty: give --force" compare --problem "$src/problems/paper_compare.json" --out "$work/old"

# A directory that holds an input of the run: --force would have deleted it (docs/formats.md §0.1).
mkdir "$work/holds"
cp "$problem" "$work/holds/problem.json"
expect_refused "--out: $work/holds holds $work/holds/problem.json, an input of this run" \
  tune --problem "$work/holds/problem.json" --max-evaluations 3 --no-figures --force --out "$work/holds"
"$quadtune" init-gains --airframe "$src/problems/airframes/x500.json" --out "$work/holds/gains.json" ||
  fail "init-gains into a directory failed"
expect_refused "holds $work/holds/gains.json, an input of this run" validate --problem "$problem" \
  --gains "$work/holds/gains.json" --count 1 --force --out "$work/holds"
expect_refused "holds $work/holds/problem.json, an input of this run" validate --problem "$work/holds/problem.json" \
  --count 1 --force --out "$work"
[ -s "$work/holds/problem.json" ] && [ -s "$work/holds/gains.json" ] || fail "a refused run deleted its inputs"

# An empty mount point cannot be replaced by rename (EBUSY): the run flew, then lost everything. In
# a private mount namespace, where one can mount (skipped where it cannot be made).
if unshare -rm true 2> /dev/null; then
  mkdir -p "$work/mounted" "$work/bound"
  unshare -rm bash -c 'mount -t tmpfs none "$1/mounted" && mount --bind "$1/bound" "$1/bound" &&
    for target in mounted bound; do
      "${@:2}" --out "$1/$target" > "$1/stdout" 2> "$1/stderr.$target"; echo $? > "$1/status.$target"
    done' - "$work" "$quadtune" "${tune[@]}"
  for target in mounted bound; do
    [ "$(cat "$work/status.$target")" -eq 2 ] || fail "a mount point as --out: exit $(cat "$work/status.$target"), not 2"
    grep -qF "$work/$target is a mount point" "$work/stderr.$target" || fail "stderr: $(cat "$work/stderr.$target")"
    ! grep -q "training scenarios" "$work/stderr.$target" || fail "work was done before refusing a mount point"
  done
else
  echo "cli_output_dir: no mount namespace here: the mount point is not tried"
fi

# Two runs on one new --out: the later must not replace the other's results. The first is held
# (SIGSTOP) while the second writes; then it finds the directory filled, leaves it and keeps its
# own beside it (exit 1).
"$quadtune" "${tune[@]}" --quiet --out "$work/same" 2> "$work/first.err" &
first=$!
for _ in $(seq 1 600); do
  [ -d "$work/.same.tmp.$first" ] && break
  sleep 0.01
done
kill -STOP "$first"
"$quadtune" "${tune[@]}" --quiet --out "$work/same" 2> /dev/null || fail "the second run on one --out failed"
cp "$work/same/gains.json" "$work/second_gains.json"
kill -CONT "$first"
wait "$first"
status=$?
[ "$status" -eq 1 ] || fail "the first run on a --out filled meanwhile exited $status, not 1: $(cat "$work/first.err")"
grep -qF "this run's results are in $work/same.$first" "$work/first.err" || fail "stderr: $(cat "$work/first.err")"
cmp -s "$work/same/gains.json" "$work/second_gains.json" || fail "the first run replaced the second's gains"
[ -s "$work/same.$first/gains.json" ] || fail "the first run's results were not kept"
! ls -a "$work" | grep -q '\.tmp\.' || fail "a temporary survived: $(ls -a "$work")"

# Output files (init-gains, schema, export, a shard) and simulate's directory: the same rules, exit 2
# before the work (they were written over, or failed with exit 1).
airframe="$src/problems/airframes/x500.json"
cp "$airframe" "$work/airframe.json"
# A device of the test's own where it may make one (old code, as root, made /dev/null a file).
mknod "$work/null" c 1 3 2> /dev/null || ln -s "$work/fifo" "$work/null"
echo old > "$work/old.json"
for command in "init-gains --airframe $work/airframe.json" "schema --format gainset"; do
  read -ra run <<< "$command"
  expect_refused "--out: $work/old.json exists; give --force" "${run[@]}" --out "$work/old.json"
  [ "$(cat "$work/old.json")" = old ] || fail "${run[0]} overwrote a file without --force"
  expect_refused "--out: $work/null is a special file" "${run[@]}" --force --out "$work/null"
  [ -c "$work/null" ] || [ -L "$work/null" ] || fail "${run[0]} replaced a device"
  expect_refused "--out: $work/fifo is a special file" "${run[@]}" --force --out "$work/fifo"
  [ -p "$work/fifo" ] || fail "${run[0]} replaced a FIFO"
  expect_refused "--out: $work/plain/x.json: $work/plain is not a directory" "${run[@]}" --out "$work/plain/x.json"
  expect_refused "--out: $work/old is a directory" "${run[@]}" --out "$work/old"
  expect_refused "--out: an empty path" "${run[@]}" --out ''
  "$quadtune" "${run[@]}" --force --out "$work/old.json" || fail "${run[0]} --force failed"
  [ "$(cat "$work/old.json")" != old ] || fail "${run[0]} --force did not overwrite"
  echo old > "$work/old.json"
done
expect_refused "--out: $work/airframe.json is an input of this run" init-gains --airframe "$work/airframe.json" \
  --force --out "$work/airframe.json"
cmp -s "$airframe" "$work/airframe.json" || fail "init-gains overwrote its own airframe"
expect_refused "--out: $work/plain is a file" validate --problem "$problem" --count 2 --shard 1/2 --out "$work/plain"
expect_refused "--out: $work/plain/sub: $work/plain is not a directory" validate --problem "$problem" --count 2 \
  --shard 1/2 --out "$work/plain/sub"
replay=(simulate --airframe "$airframe" --rotor-commands "$src/problems/replays/x500_manoeuvre.csv" --no-figures)
expect_refused "--out: $work/plain is a file" "${replay[@]}" --out "$work/plain"
expect_refused "--out: $work/null is a special file" "${replay[@]}" --out "$work/null"
expect_refused "--out: $work/plain/sub: $work/plain is not a directory" simulate --problem "$problem" --no-figures \
  --out "$work/plain/sub"
expect_refused "--out: an empty path" "${tune[@]}" --out ''  # was taken for the default results/<problem>

# A problem's name is a path component (results/<name>): ".", "..", a newline, a NUL, a space or a
# slash are refused by the loader (names are letters, digits, '_', '.' and '-').
for i in 0 1 2 3 4 5; do
  /usr/bin/python3 - "$problem" "$work/named.json" "$i" <<'PY' || fail "could not write the named problem"
import json, sys
p = json.load(open(sys.argv[1]))
p["name"] = [".", "..", "a\nb", "a\u0000b", "a b", "a/b"][int(sys.argv[3])]
json.dump(p, open(sys.argv[2], "w"))
PY
  expect_refused "$work/named.json: /name: must be a non-empty name of letters, digits, '_', '.' and '-', not \".\" or \"..\"" \
    tune --problem "$work/named.json" --no-figures
done
# A reader that goes away (| head -1): SIGPIPE killed tune with exit 141, nothing written and the
# staging directory left behind. Now the terminal output is lost and the run ends as it would.
"$quadtune" "${tune[@]}" --out "$work/piped" 2>&1 | head -1 > /dev/null
status=${PIPESTATUS[0]}
[ "$status" -eq 0 ] || fail "tune whose reader went away exited with $status, not 0"
[ -s "$work/piped/gains.json" ] || fail "tune whose reader went away wrote no gains.json"
! ls -a "$work" | grep -q '\.tmp\.' || fail "tune whose reader went away left a temporary: $(ls -a "$work")"
echo "cli_output_dir: ok"
