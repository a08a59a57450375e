# One library per layer; each uses only the layers below it (tests/architecture checks that no
# header of a lower layer includes one of a higher layer):
#   core     math and JSON reading shared by plant and runtime (Eigen, nlohmann-json)
#   plant    the quadrotor's rigid-body dynamics and its integrators (RK4, SUNDIALS CVODE)
#   runtime  the deployable controller and its gain-set reader (core only: Eigen, nlohmann-json)
#   sim      closed- and open-loop flights, references, scenarios, metrics (plant + runtime)
#   tune     the simulation as a cost, searched by NLopt and Ceres (sim)
#   io       every file format, read and written (tune, sim)
#   report   figures (io)
#   workflow the commands' runs (tune, compare, ...) as functions returning result structs (report)
#   the quadtune command line (cli/) parses options, calls the workflow and prints.
function(quadtune_layer name)
  add_library(quadtune_${name} ${ARGN})
  add_library(quadtune::${name} ALIAS quadtune_${name})
  target_include_directories(quadtune_${name} PUBLIC
    $<BUILD_INTERFACE:${QUADTUNE_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
  target_compile_features(quadtune_${name} PUBLIC cxx_std_20)
  set_target_properties(quadtune_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()

quadtune_layer(core core/strict_json.cc core/json_format.cc core/rules.cc)
target_link_libraries(quadtune_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json)

quadtune_layer(plant plant/integrator.cc plant/cvode_integrator.cc)
target_link_libraries(quadtune_plant PUBLIC quadtune::core PRIVATE SUNDIALS::cvode)

quadtune_layer(runtime runtime/gains.cc runtime/gain_set_file.cc runtime/rotor_json.cc)
target_link_libraries(quadtune_runtime PUBLIC quadtune::core)

quadtune_layer(sim
  sim/open_loop.cc
  sim/closed_loop.cc
  sim/flight_record.cc
  sim/starting_gains.cc
  sim/problem.cc
  sim/simulation.cc
  sim/reference.cc
  sim/scenario.cc
  sim/distribution.cc
  sim/monte_carlo.cc
  sim/parallel_for.cc
  sim/requirements.cc
)
target_link_libraries(quadtune_sim PUBLIC quadtune::plant quadtune::runtime PRIVATE Threads::Threads)
target_compile_definitions(quadtune_sim PRIVATE QUADTUNE_VERSION="${PROJECT_VERSION}")

quadtune_layer(tune
  tune/search_space.cc
  tune/tuning_spec.cc
  tune/flight_cost.cc
  tune/jet_cost.cc
  tune/jet_cost_4.cc
  tune/jet_cost_8.cc
  tune/jet_cost_12.cc
  tune/jet_cost_16.cc
  tune/risk_measure.cc
  tune/tuning_cost.cc
  tune/tuner.cc
  tune/tuning_record.cc
  tune/sensitivity.cc
  tune/nlopt_stage.cc
  tune/worst_case.cc
  tune/nlopt_names.cc
  tune/ceres_stage.cc
)
target_link_libraries(quadtune_tune PUBLIC quadtune::sim PRIVATE NLopt::nlopt_cxx Ceres::ceres Threads::Threads)
# The flight's Jet arithmetic is thousands of tiny fixed-size Eigen loops: GCC's default inlining
# limits leave them as calls. Raising them makes one exact gradient 2.5x faster (bench_tune); the
# results do not change (ISO C++ mode: no floating-point contraction). Not in the sanitizer build,
# where these limits keep each Jet translation unit compiling for over 7 minutes.
set(jet_sources tune/jet_cost_4.cc tune/jet_cost_8.cc tune/jet_cost_12.cc tune/jet_cost_16.cc)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND NOT QUADTUNE_SANITIZE)
  set(inlining "--param=max-inline-insns-single=2000;--param=inline-unit-growth=400;--param=large-function-growth=400")
  set_source_files_properties(tune/flight_cost.cc PROPERTIES COMPILE_OPTIONS "${inlining}")
  # QUADTUNE_JET_AVX2 (top-level CMakeLists.txt): only the Jet instantiations get AVX2. Eigen's
  # alignment stays at the baseline's 16 bytes, so every struct they share with the other translation
  # units keeps its layout; without FMA and in ISO mode (no contraction) the Jet arithmetic is
  # element-wise, so the gradient is the same bits as the baseline's. tests/architecture/
  # check_isa_isolation.py checks that no inline function these units share with the others was
  # compiled with AVX (the linker keeps one copy of each, and the rest of the tool is baseline x86-64).
  if(QUADTUNE_JET_AVX2)
    string(APPEND inlining ";-mavx2;-DEIGEN_MAX_ALIGN_BYTES=16")
    set_source_files_properties(tune/jet_cost.cc PROPERTIES COMPILE_DEFINITIONS QUADTUNE_JET_AVX2=1)
  endif()
  set_source_files_properties(${jet_sources} PROPERTIES COMPILE_OPTIONS "${inlining}")
  # Even with these limits GCC leaves many of Eigen's loops over a Jet's derivative part (12 to 32
  # doubles) as calls, and the call is most of their cost: Eigen's EIGEN_STRONG_INLINE, plain
  # `inline` on GCC, becomes always_inline here. One exact gradient at 12 gains: 112 ms -> 63 ms,
  # the same bits (bench_tune GradientAtGains; docs/performance.md §1).
  set_property(SOURCE ${jet_sources} APPEND PROPERTY COMPILE_DEFINITIONS
               "EIGEN_STRONG_INLINE=inline __attribute__((always_inline))")
endif()

quadtune_layer(io
  io/airframe_file.cc
  io/csv.cc
  io/disturbance_set.cc
  io/requirements_file.cc
  io/flight_files.cc
  io/output_files.cc
  io/tuning_journal.cc
  io/problem_file.cc
  io/reference_json.cc
  io/scenario_json.cc
  io/sha256.cc
  io/tuning_json.cc
  io/validation_files.cc
  io/gain_export.cc
)
target_link_libraries(quadtune_io PUBLIC quadtune::tune PRIVATE NLopt::nlopt_cxx Threads::Threads)

quadtune_layer(report report/figures.cc report/validation_report.cc report/comparison.cc)
target_link_libraries(quadtune_report PUBLIC quadtune::io)

quadtune_layer(workflow
  workflow/flight_inputs.cc
  workflow/simulate.cc
  workflow/validate.cc
  workflow/tune.cc
  workflow/compare.cc
  workflow/robust.cc
  workflow/margins.cc
)
target_link_libraries(quadtune_workflow PUBLIC quadtune::report)

add_executable(quadtune
  cli/main.cc
  cli/simulate_command.cc
  cli/init_gains_command.cc
  cli/tune_command.cc
  cli/validate_command.cc
  cli/compare_command.cc
  cli/robust_command.cc
  cli/version.cc
  cli/mpi_world.cc
  cli/mpi_deadline.cc
  cli/export_command.cc
  cli/schema_command.cc
)
target_link_libraries(quadtune PRIVATE quadtune::workflow CLI11::CLI11 ${CMAKE_DL_LIBS})
target_include_directories(quadtune PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
set_target_properties(quadtune PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
# Open MPI in a module of its own, loaded beside the executable only under mpirun (cli/mpi_module.hpp).
add_library(quadtune_mpi MODULE cli/mpi_module.cc)
target_link_libraries(quadtune_mpi PRIVATE MPI::MPI_CXX)
target_compile_features(quadtune_mpi PRIVATE cxx_std_20)
target_compile_definitions(quadtune_mpi PRIVATE OMPI_SKIP_MPICXX MPICH_SKIP_MPICXX)  # the C API only
target_include_directories(quadtune_mpi PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${QUADTUNE_SOURCE_DIR}/include)
set_target_properties(quadtune_mpi PROPERTIES PREFIX "" LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}
                                              CXX_VISIBILITY_PRESET hidden)
add_dependencies(quadtune quadtune_mpi)
# The commit of the checkout at configure time, recorded in tuned gain sets.
execute_process(COMMAND git rev-parse --short=12 HEAD WORKING_DIRECTORY ${QUADTUNE_SOURCE_DIR}
                OUTPUT_VARIABLE QUADTUNE_GIT_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT QUADTUNE_GIT_COMMIT)
  set(QUADTUNE_GIT_COMMIT unknown)
endif()
target_compile_definitions(quadtune PRIVATE QUADTUNE_VERSION="${PROJECT_VERSION}" QUADTUNE_GIT_COMMIT="${QUADTUNE_GIT_COMMIT}"
                                            QUADTUNE_BUILD_TYPE="$<IF:$<CONFIG:>,unspecified,$<CONFIG>>")

# Deployment: `cmake --install` puts the runtime library, its headers and a package config under
# the prefix; another project then uses find_package(quadtune CONFIG) and quadtune::runtime.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
# The installed package is the runtime layer and the core it stands on, as whole folders.
set_target_properties(quadtune_runtime PROPERTIES EXPORT_NAME runtime)
set_target_properties(quadtune_core PROPERTIES EXPORT_NAME core)
install(TARGETS quadtune_core quadtune_runtime EXPORT quadtuneTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${QUADTUNE_SOURCE_DIR}/include/quadtune/core ${QUADTUNE_SOURCE_DIR}/include/quadtune/runtime
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/quadtune)
install(EXPORT quadtuneTargets NAMESPACE quadtune:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/quadtune)
configure_package_config_file(${QUADTUNE_SOURCE_DIR}/cmake/quadtuneConfig.cmake.in
                              ${CMAKE_CURRENT_BINARY_DIR}/quadtuneConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/quadtune)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/quadtuneConfigVersion.cmake
                                 VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/quadtuneConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/quadtuneConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/quadtune)
