cmake_minimum_required(VERSION 3.20)
project(quadtune VERSION 0.1.0 LANGUAGES CXX)

# Release by default: the simulator is the tuner's inner loop.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(QUADTUNE_BUILD_TESTS "Build the test suite" ON)
option(QUADTUNE_BUILD_BENCHMARKS "Build the benchmarks" ON)
option(QUADTUNE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
# The tuner's Jet translation units (the exact gradient, docs/cost.md §5.1) with 256-bit AVX2 vectors:
# a Jet<double, 12>'s derivative part is three registers instead of six, and one gradient costs about
# half as much. On by default where the building CPU has AVX2; the rest of the tool stays baseline
# x86-64, and tuning on a CPU without AVX2 stops with a message naming this option.
set(QUADTUNE_JET_AVX2_DEFAULT OFF)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64)$" AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU"
   AND NOT CMAKE_CROSSCOMPILING)
  include(CheckCXXSourceRuns)
  check_cxx_source_runs("int main() { return __builtin_cpu_supports(\"avx2\") ? 0 : 1; }" QUADTUNE_BUILD_CPU_HAS_AVX2)
  if(QUADTUNE_BUILD_CPU_HAS_AVX2)
    set(QUADTUNE_JET_AVX2_DEFAULT ON)
  endif()
endif()
option(QUADTUNE_JET_AVX2 "Compile the tuner's Jet gradient with AVX2 (x86-64, GCC)" ${QUADTUNE_JET_AVX2_DEFAULT})
# cmake/StaticSolverLibraries.cmake: Ceres' solver stack from its static archives (faster start-up).
set(QUADTUNE_STATIC_SOLVERS_DEFAULT OFF)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set(QUADTUNE_STATIC_SOLVERS_DEFAULT ON)
endif()
option(QUADTUNE_STATIC_SOLVERS "Link Ceres' glog, SuiteSparse, LAPACK and BLAS from their static archives (GCC)"
       ${QUADTUNE_STATIC_SOLVERS_DEFAULT})
option(QUADTUNE_FUZZ "Build the libFuzzer harnesses of tests/fuzz too (clang only: CMAKE_CXX_COMPILER=clang++-14)" OFF)

add_compile_options(-Wall -Wextra)
# Sanitizers (docs/testing.md §3.1). Before any target: add_compile_options reaches only targets
# created after it. -fno-sanitize-recover=all: an UndefinedBehaviorSanitizer report aborts the
# process, so it fails the test (or is a fuzzer finding) instead of scrolling past. A fuzz build is
# a sanitized build whose libraries also carry libFuzzer's coverage instrumentation, so one
# instrumented build (scripts/test-sanitize.sh: build-sanitize) serves the unit tests and the fuzzers.
if(QUADTUNE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "QUADTUNE_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++-14")
  endif()
  set(QUADTUNE_SANITIZE ON CACHE BOOL "" FORCE)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
if(QUADTUNE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# A missing dependency stops here and names the Debian package that provides it.
macro(quadtune_require package debian)
  find_package(${package} ${ARGN} QUIET)
  if(NOT ${package}_FOUND)
    message(FATAL_ERROR "quadtune needs ${package}: install the Debian package '${debian}' "
                        "(scripts/setup.sh installs everything).")
  endif()
endmacro()

quadtune_require(Eigen3 libeigen3-dev 3.4 CONFIG)
quadtune_require(nlohmann_json nlohmann-json3-dev 3.11 CONFIG)
# SUNDIALS' CMake config calls find_dependency(OpenMP): name OpenMP's package, not SUNDIALS', when
# it is OpenMP that is missing (clang-14's is libomp-14-dev, GCC's comes with libgcc-12-dev).
string(REGEX MATCH "^[0-9]+" quadtune_compiler_major "${CMAKE_CXX_COMPILER_VERSION}")
set(quadtune_openmp_package libgcc-${quadtune_compiler_major}-dev)
if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  set(quadtune_openmp_package libomp-${quadtune_compiler_major}-dev)
endif()
quadtune_require(OpenMP ${quadtune_openmp_package})
quadtune_require(SUNDIALS libsundials-dev 6.4 CONFIG COMPONENTS cvode)
quadtune_require(NLopt libnlopt-cxx-dev 2.7 CONFIG PATHS /usr/lib/x86_64-linux-gnu/cmake/nlopt_cxx NO_DEFAULT_PATH)
quadtune_require(Ceres libceres-dev 2.1 CONFIG)
if(QUADTUNE_STATIC_SOLVERS)
  include(cmake/StaticSolverLibraries.cmake)
endif()
quadtune_require(CLI11 libcli11-dev 2.1 CONFIG)
quadtune_require(MPI libopenmpi-dev COMPONENTS CXX)  # validate and tune beyond one machine (mpirun)
find_package(Threads REQUIRED)

set(QUADTUNE_SOURCE_DIR "${CMAKE_CURRENT_SOURCE_DIR}")
add_subdirectory(src)
if(QUADTUNE_SANITIZE)
  # The ceres::Jet instantiations are compiled plain (-O1, no sanitizer): instrumented, each takes
  # minutes to compile and seconds a flight, and the templates they instantiate are the ones the
  # double flights run instrumented (tune/flight_cost_impl.hpp).
  set(plain_jets)
  foreach(width 4 8 12 16)
    list(APPEND plain_jets src/tune/jet_cost_${width}.cc)
  endforeach()
  set_source_files_properties(${plain_jets} DIRECTORY src PROPERTIES COMPILE_OPTIONS "-O1;-fno-sanitize=all")
endif()

if(QUADTUNE_BUILD_TESTS)
  quadtune_require(GTest libgtest-dev CONFIG)
  enable_testing()
  add_subdirectory(tests)
endif()
if(QUADTUNE_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(QUADTUNE_BUILD_BENCHMARKS)
  quadtune_require(benchmark libbenchmark-dev CONFIG)
  add_subdirectory(bench)
endif()
