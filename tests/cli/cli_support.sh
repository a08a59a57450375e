# Sourced by the command-line tests (tests/cli/test_*_cli.sh) with the quadtune binary and the
# source tree as $1 and $2: a temporary directory removed at exit, fail, and the bad-input check.
set -u
quadtune=$1
src=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

# expect_exit_2 <message fragment> <output path or -> <quadtune arguments...>: quadtune exits with
# status 2, says <fragment> on stderr, and (unless -) leaves <output path> unwritten.
expect_exit_2() {
  local fragment=$1 out=$2
  shift 2
  [ "$out" = - ] || rm -rf "$out"
  "$quadtune" "$@" > "$work/stdout" 2> "$work/stderr"
  local status=$?
  [ "$status" -eq 2 ] || fail "expected exit status 2, got $status for: $*"
  grep -qF -- "$fragment" "$work/stderr" || fail "stderr lacks '$fragment': $(cat "$work/stderr")"
  [ "$out" = - ] || [ ! -e "$out" ] || fail "a rejected run wrote $out"
}

# shortened_problem <source problem> <target> <python statements on p>: writes the problem with its
# paths made absolute (airframe, gain_set, the comparison's gain sets), after the statements have
# edited p (shorter flights, fewer scenarios, smaller stages) — each test's cheap copy.
shortened_problem() {
  /usr/bin/python3 - "$1" "$2" "$3" <<'PY' || fail "could not write the test problem $2"
import json, os, sys
source, target, edits = sys.argv[1:]
p = json.load(open(source))
here = os.path.dirname(os.path.abspath(source))
for key in ("airframe", "gain_set"):
    p[key] = os.path.join(here, p[key])
for c in p.get("comparison", {}).get("controllers", []):
    c["gain_set"] = os.path.join(here, c["gain_set"])
exec(edits)
json.dump(p, open(target, "w"), indent=2)
PY
}

# wait_for_staging <name>: waits (up to 30 s) until a run has made its staging directory
# $work/.<name>.tmp.<pid> (io/output_files.hpp), i.e. has got past its checks into the work.
wait_for_staging() {
  for _ in $(seq 1 1500); do
    ls -a "$work" | grep -q "^\.$1\.tmp\." && return 0
    sleep 0.02
  done
}

# $default_sigint <command...> runs the command with SIGINT at its default action, as in a
# terminal's foreground job (a simple command, so that $! is the command's own process). A script
# started in the background hands its background jobs SIGINT ignored (POSIX), bash cannot undo
# that, and mpirun then loses Ctrl-C.
default_sigint=(/usr/bin/python3 -c 'import os, signal, sys; signal.signal(signal.SIGINT, signal.SIG_DFL); os.execvp(sys.argv[1], sys.argv[1:])')
