#!/usr/bin/env bash
# libFuzzer on every input loader (docs/testing.md §3.2): builds the harnesses of tests/fuzz in the
# sanitized clang-14 build (build-sanitize: -DQUADTUNE_FUZZ=ON, ASan+UBSan, RelWithDebInfo; the
# same configuration as scripts/test-sanitize.sh) and runs each for a bounded time on a corpus
# seeded with the shipped files, as many at a time as there are cores (libFuzzer's -seed=1).
#   scripts/fuzz.sh [seconds-per-loader] [loader...]     (default 30 s, every loader)
#   scripts/fuzz.sh --runs N [loader...]                  N inputs per loader, the same ones every time
# The growing corpus stays in build-sanitize/corpus/<loader> (a later run starts from it). --runs is
# deterministic instead: -runs=N from the seeds alone (a fresh corpus in build-sanitize/corpus-runs/),
# so it fuzzes exactly the inputs another checkout of the same commit fuzzed. A finding
# (crash, sanitizer report, leak, exception other than InputError, a timeout over 10 s, a broken
# FUZZ_REQUIRE) is written to build-sanitize/artifacts/<loader>/ and makes the script exit 1;
# reproduce it with build-sanitize/fuzz/fuzz_<loader> <artifact>.
set -euo pipefail
cd "$(dirname "$0")/.."
runs=0
if [ "${1:-}" = "--runs" ]; then
  runs=${2:?--runs needs a count}
  shift 2
  seconds=0
else
  seconds=${1:-30}
  shift || true
fi
loaders=("$@")
[ ${#loaders[@]} -gt 0 ] || loaders=(airframe problem gain_set disturbance_set requirements rotor_commands_csv reference_csv shard journal)
bash scripts/setup.sh
build=build-sanitize
source scripts/build-env.sh
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++-14 -DQUADTUNE_FUZZ=ON \
  -DQUADTUNE_BUILD_BENCHMARKS=OFF "${QUADTUNE_LAUNCHER[@]}" > /dev/null
cmake --build "$build" -j"$(nproc)" --target fuzzers

# Seeds: the shipped files of each format.
seeds() {
  case $1 in
    airframe) ls problems/airframes/*.json ;;
    problem) ls problems/*.json ;;
    gain_set) ls problems/gainsets/*.json results/*/gains.json ;;
    disturbance_set) ls problems/disturbances/*.json ;;
    requirements) ls problems/requirements/*.json ;;
    rotor_commands_csv) ls problems/replays/*.csv ;;
    reference_csv) ls tests/fuzz/seeds/reference_csv/*.csv ;;
    shard) ls tests/fuzz/seeds/shard/*.json ;;
    journal) ls tests/fuzz/seeds/journal/*.bin ;;
    *) echo "unknown loader '$1'" >&2; exit 2 ;;
  esac
}
# Dictionary: JSON syntax plus the keys and string values of the format's schema; CSV tokens for the CSV loaders.
dictionary() {
  local schema
  case $1 in
    airframe) schema=airframe ;; problem) schema=problem ;; gain_set) schema=gainset ;;
    disturbance_set) schema=disturbance_set ;; requirements) schema=requirements ;;
    shard | journal) cp tests/fuzz/json.dict "$2"; return ;;
    *) cp tests/fuzz/csv.dict "$2"; return ;;
  esac
  cp tests/fuzz/json.dict "$2"
  python3 - "schemas/$schema.schema.json" >> "$2" <<'PY'
import json, sys
words = set()
def walk(node):
    if isinstance(node, dict):
        for key, value in node.items():
            if key == "properties" and isinstance(value, dict):
                words.update(value)
            if key in ("enum", "const"):
                words.update(v for v in (value if isinstance(value, list) else [value]) if isinstance(v, str))
            walk(value)
    elif isinstance(node, list):
        for value in node:
            walk(value)
walk(json.load(open(sys.argv[1])))
for w in sorted(words):
    print('"\\x22' + w.replace("\\", "\\\\").replace('"', '\\"') + '\\x22"')
PY
}

# The harnesses write every input to a scratch file (tests/fuzz/fuzz_support.hpp): on a tmpfs when
# there is one, since writing it to disk costs more than loading it (docs/testing.md §3.2).
if [ -z "${TMPDIR:-}" ] && [ -d /dev/shm ] && [ -w /dev/shm ]; then export TMPDIR=/dev/shm; fi
# fuzz_one LOADER: one harness for its budget; its line of the summary goes to $build/fuzz_LOADER.result.
fuzz_one() {
  local loader=$1
  local seed_dir=$build/seeds/$loader corpus=$build/corpus/$loader artifacts=$build/artifacts/$loader/
  local budget=(-max_total_time="$seconds" -seed=1)
  if [ "$runs" -gt 0 ]; then
    corpus=$build/corpus-runs/$loader
    rm -rf "$corpus"
    budget=(-runs="$runs" -seed=1)
  fi
  rm -rf "$seed_dir" && mkdir -p "$seed_dir" "$corpus" "$artifacts"
  for f in $(seeds "$loader"); do cp "$f" "$seed_dir/${f//\//_}"; done  # results/*/gains.json share a name
  dictionary "$loader" "$build/$loader.dict"
  local log=$build/fuzz_$loader.log result=$build/fuzz_$loader.result
  echo "fuzz_$loader: ${budget[*]} (log $log)"
  local status=0 start executed
  start=$(date +%s)
  "$build/fuzz/fuzz_$loader" "${budget[@]}" -timeout=10 -rss_limit_mb=2048 -max_len=65536 \
    -dict="$build/$loader.dict" -artifact_prefix="$artifacts" "$corpus" "$seed_dir" > "$log" 2>&1 || status=$?
  executed=$(grep -Eo '^#[0-9]+[[:space:]]+DONE' "$log" | grep -Eo '[0-9]+' || true)
  if [ $status -ne 0 ] || [ -z "$executed" ]; then
    echo "FINDING fuzz_$loader: exit $status, see $log and $artifacts" > "$result"
    tail -40 "$log" >&2
  else
    echo "fuzz_$loader: #$executed DONE in $(( $(date +%s) - start )) s, clean (corpus $(ls "$corpus" | wc -l) inputs)" > "$result"
  fi
}

# As many harnesses at a time as there are cores; each is one process with its own corpus.
for loader in "${loaders[@]}"; do
  rm -f "$build/fuzz_$loader.result"
  while [ "$(jobs -rp | wc -l)" -ge "$(nproc)" ]; do wait -n || true; done
  fuzz_one "$loader" &
done
wait
failed=()
for loader in "${loaders[@]}"; do
  result=$build/fuzz_$loader.result
  [ -f "$result" ] || echo "FINDING fuzz_$loader: the harness left no result" > "$result"
  cat "$result"
  grep -q '^FINDING' "$result" && failed+=("$loader")
done
[ ${#failed[@]} -eq 0 ] || { echo "fuzz: findings in: ${failed[*]}" >&2; exit 1; }
