#!/usr/bin/env bash
# What every quadtune process maps at start (docs/performance.md §3): no Open MPI (it is the module
# quadtune_mpi.so, loaded only under mpirun: cli/mpi_module.hpp), and, with QUADTUNE_STATIC_SOLVERS,
# none of Ceres' shared solver libraries. Then the module's own paths: under mpirun it is found
# beside the executable; without it, an mpirun-launched process stops with a message naming it.
#   check_startup_libraries.sh QUADTUNE_EXECUTABLE STATIC_SOLVERS(ON|OFF)
set -euo pipefail
quadtune=$1 static=$2
fail() { echo "FAIL: $*" >&2; exit 1; }
libraries=$(ldd "$quadtune" | awk '{print $1}')
echo "$quadtune maps $(echo "$libraries" | wc -l) shared objects at start:" $libraries
if grep -E 'libmpi|libopen-(pal|rte)|libhwloc|libevent|libpmix' <<< "$libraries"; then
  fail "Open MPI is loaded by every process: link it only into quadtune_mpi.so"
fi
if [ "$static" = ON ] && grep -E 'libglog|libgflags|libcholmod|libspqr|libcxsparse|liblapack|libblas|libatlas|libgfortran' <<< "$libraries"; then
  fail "QUADTUNE_STATIC_SOLVERS is on, but a solver library above is shared"
fi
module=$(dirname "$quadtune")/quadtune_mpi.so
[ -f "$module" ] || fail "$module is not built beside the executable"
grep -q libmpi <<< "$(ldd "$module")" || fail "$module does not link Open MPI"

# An mpirun-launched process (its environment names a job of 2) without the module beside it.
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cp "$quadtune" "$work/quadtune"
status=0
OMPI_COMM_WORLD_SIZE=2 "$work/quadtune" schema --format problem > "$work/out" 2> "$work/err" || status=$?
[ "$status" -eq 1 ] || fail "without its MPI module an mpirun-launched quadtune exited $status, not 1"
grep -q "cannot load $work/quadtune_mpi.so" "$work/err" || fail "the message does not name the module: $(cat "$work/err")"
[ ! -s "$work/out" ] || fail "it wrote output anyway"
# A plain process needs no module at all.
"$work/quadtune" schema --format problem > "$work/out" || fail "a plain quadtune without quadtune_mpi.so failed"
echo "OK"
