#!/usr/bin/env bash
# Installs every Debian package quadtune needs to build, test, fuzz, benchmark and plot.
# Non-interactive and idempotent: when everything is present it returns in about a second.
set -euo pipefail

packages=(
  cmake g++ make git python3
  ccache                 # compiler cache: scripts/build-env.sh (a rebuild, a second clone, the sanitized tree)
  libeigen3-dev          # Eigen 3.4: fixed-size math in the plant and controller
  libceres-dev           # Ceres Solver 2.1: trust-region tuning with ceres::Jet derivatives
  libgoogle-glog-dev libgflags-dev libsuitesparse-dev libatlas-base-dev libgfortran-12-dev
                         # the static archives of Ceres' solver stack (cmake/StaticSolverLibraries.cmake)
  libnlopt-cxx-dev libnlopt-dev   # NLopt 2.7: global and local searches
  libsundials-dev        # SUNDIALS 6.4: CVODE adaptive integrator
  nlohmann-json3-dev     # nlohmann-json 3.11: every file format
  libcli11-dev           # CLI11: the command line
  libgtest-dev           # GoogleTest: the test suite
  libbenchmark-dev       # Google Benchmark: the benchmarks
  gnuplot-nox            # figures (PNG via the pngcairo terminal)
  python3-jsonschema     # the schema test (tests/schemas/check_schemas.py)
  python3-yaml           # the export test parses the ROS 2 parameter file (tests/cli/test_export_cli.sh)
  libopenmpi-dev openmpi-bin   # Open MPI: mpirun -n K quadtune validate
  clang-14 libclang-rt-14-dev  # libFuzzer and its sanitizer runtimes: the harnesses of tests/fuzz (scripts/fuzz.sh)
  libomp-14-dev          # clang's OpenMP: SUNDIALS' CMake config asks for OpenMP (the clang-14 fuzz build)
)

if dpkg-query -W -f='${Status}\n' "${packages[@]}" 2>/dev/null | grep -vq '^install ok installed$' \
   || [ "$(dpkg-query -W -f='${Status}\n' "${packages[@]}" 2>/dev/null | wc -l)" -ne "${#packages[@]}" ]; then
  sudo=""
  if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
  echo "quadtune setup: installing Debian packages: ${packages[*]}" >&2
  $sudo apt-get update
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y --no-install-recommends \
    -o DPkg::Lock::Timeout=600 "${packages[@]}"
fi
