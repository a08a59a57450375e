# Ceres' solver stack linked from its static archives (docs/performance.md §3: start-up). Debian's
# Ceres::ceres is already libceres.a, but its link interface names the shared glog, gflags,
# SuiteSparse, CXSparse, LAPACK, BLAS and ATLAS, which with the Fortran runtime are 16 of the 28
# shared libraries every quadtune process maps at start, `simulate` as much as `tune`. Their static
# archives ship in the same -dev packages (libceres-dev depends on them); linked from those, quadtune
# maps 12 shared objects at start instead of 28 (tests/architecture/check_startup_libraries.sh).
# METIS has no archive in Debian; it, glog's libunwind, OpenMP's runtime (SuiteSparse) and the C++
# runtime stay shared.
set(_quadtune_static_archives glog gflags spqr cholmod amd camd ccolamd colamd suitesparseconfig cxsparse
    lapack f77blas cblas atlas blas)
set(_quadtune_static_paths "")
foreach(_name IN LISTS _quadtune_static_archives)
  find_library(QUADTUNE_STATIC_${_name} NAMES lib${_name}.a)
  if(NOT QUADTUNE_STATIC_${_name})
    message(WARNING "QUADTUNE_STATIC_SOLVERS: lib${_name}.a not found: linking Ceres' shared libraries")
    return()
  endif()
  list(APPEND _quadtune_static_paths ${QUADTUNE_STATIC_${_name}})
endforeach()
foreach(_name gfortran quadmath)
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=lib${_name}.a
                  OUTPUT_VARIABLE QUADTUNE_STATIC_${_name} OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(NOT IS_ABSOLUTE "${QUADTUNE_STATIC_${_name}}" OR NOT EXISTS "${QUADTUNE_STATIC_${_name}}")
    message(WARNING "QUADTUNE_STATIC_SOLVERS: lib${_name}.a not found: linking Ceres' shared libraries")
    return()
  endif()
  list(APPEND _quadtune_static_paths ${QUADTUNE_STATIC_${_name}})
endforeach()
find_library(QUADTUNE_METIS NAMES metis libmetis.so.5 REQUIRED)  # SuiteSparse depends on the runtime package only
# The order is the link order: each archive before the ones it calls. METIS after CHOLMOD (its user).
list(INSERT _quadtune_static_paths 9 ${QUADTUNE_METIS})
set_target_properties(Ceres::ceres PROPERTIES INTERFACE_LINK_LIBRARIES
                      "Threads::Threads;${_quadtune_static_paths};unwind;gomp;rt;m;Eigen3::Eigen")
message(STATUS "Ceres' solver stack: static archives (QUADTUNE_STATIC_SOLVERS)")
