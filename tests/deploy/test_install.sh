#!/usr/bin/env bash
# Installs quadtune's runtime into a temporary prefix and builds a consumer project against it
# with find_package(quadtune CONFIG); the consumer then flies shipped gain sets at hover.
set -eu
build=$1
src=$2
# Optional: compile and link flags for the consumer. A sanitized build installs an instrumented static
# runtime, which links only into a consumer built with the same -fsanitize flags.
consumer_flags=${3:-}
# In the build directory, at a fixed path: with the build's compiler cache (scripts/build-env.sh keys it
# on paths relative to the checkout) the consumer's compile is a cache hit on a second run.
work=$build/deploy_test
rm -rf "$work" && mkdir -p "$work"
trap 'rm -rf "$work"' EXIT
launcher=()
if [ -n "${CCACHE_BASEDIR:-}" ] && command -v ccache > /dev/null; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
cmake --install "$build" --prefix "$work/prefix" > "$work/install.log"
[ -f "$work/prefix/lib/cmake/quadtune/quadtuneConfig.cmake" ] || { echo "FAIL: no package config installed"; exit 1; }
if find "$work/prefix" -name '*ceres*' -o -name '*nlopt*' -o -name '*sundials*' | grep -q .; then
  echo "FAIL: the runtime install carries an optimizer or integrator"; exit 1
fi
cmake -S "$src/tests/deploy" -B "$work/consumer" -DCMAKE_PREFIX_PATH="$work/prefix" \
  -DCMAKE_CXX_FLAGS="$consumer_flags" -DCMAKE_EXE_LINKER_FLAGS="$consumer_flags" "${launcher[@]}" > "$work/configure.log"
cmake --build "$work/consumer" > "$work/build.log"
"$work/consumer/fly_gain_set" "$src/problems/gainsets/paper_nntsmc.json"
"$work/consumer/fly_gain_set" "$src/results/x500_figure_eight/gains.json"
echo "deploy: all checks passed"
