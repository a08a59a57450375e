# Layers, each a library of its own:
#   runtime  the deployable controller (Eigen + nlohmann-json only)
#   sim      plant, integrators, references, scenarios, simulator, file formats (adds SUNDIALS)
#   the quadtune command line
add_library(quadtune_runtime
  runtime/gains.cc
  runtime/gain_set_file.cc
  runtime/rotor_json.cc
  io/strict_json.cc
)
add_library(quadtune::runtime ALIAS quadtune_runtime)
target_include_directories(quadtune_runtime PUBLIC
  $<BUILD_INTERFACE:${QUADTUNE_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(quadtune_runtime PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json)
target_compile_features(quadtune_runtime PUBLIC cxx_std_20)
set_target_properties(quadtune_runtime PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_library(quadtune_sim)
add_library(quadtune::sim ALIAS quadtune_sim)
target_link_libraries(quadtune_sim PUBLIC quadtune::runtime PRIVATE SUNDIALS::cvode)
target_compile_definitions(quadtune_sim PRIVATE QUADTUNE_VERSION="${PROJECT_VERSION}")
# plant and integrators
target_sources(quadtune_sim PRIVATE
  plant/airframe.cc
  sim/integrator.cc
  sim/cvode_integrator.cc
  sim/open_loop.cc
  sim/closed_loop.cc
  sim/flight_record.cc
  sim/starting_gains.cc
  sim/simulation.cc
)
# file formats
target_sources(quadtune_sim PRIVATE
  io/airframe_file.cc
  io/csv.cc
  io/output_files.cc
  io/sha256.cc
  io/problem_file.cc
)
# references and scenarios
target_sources(quadtune_sim PRIVATE
  sim/reference.cc
  sim/scenario.cc
  io/reference_json.cc
  io/scenario_json.cc
)
# reports
target_sources(quadtune_sim PRIVATE report/figures.cc)

# tune: the simulation as a cost, searched by NLopt and Ceres
add_library(quadtune_tune
  tune/search_space.cc
  tune/tuning_spec.cc
  tune/flight_cost.cc
  tune/jet_cost.cc
  tune/jet_cost_4.cc
  tune/jet_cost_8.cc
  tune/jet_cost_12.cc
  tune/jet_cost_16.cc
  tune/jet_cost_32.cc
  tune/tuning_cost.cc
  tune/tuner.cc
  tune/nlopt_stage.cc
  tune/ceres_stage.cc
)
add_library(quadtune::tune ALIAS quadtune_tune)
target_link_libraries(quadtune_tune PUBLIC quadtune::sim PRIVATE NLopt::nlopt_cxx Ceres::ceres Threads::Threads)
# The flight's Jet arithmetic is thousands of tiny fixed-size Eigen loops: GCC's default inlining
# limits leave them as calls. Raising them makes one exact gradient 2.5x faster (bench_tune); the
# results do not change (ISO C++ mode: no floating-point contraction).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(tune/flight_cost.cc tune/jet_cost_4.cc tune/jet_cost_8.cc tune/jet_cost_12.cc
                              tune/jet_cost_16.cc tune/jet_cost_32.cc
    PROPERTIES COMPILE_OPTIONS "--param=max-inline-insns-single=2000;--param=inline-unit-growth=400;--param=large-function-growth=400")
endif()

add_executable(quadtune
  cli/main.cc
  cli/simulate_command.cc
  cli/init_gains_command.cc
  cli/tune_command.cc
)
target_link_libraries(quadtune PRIVATE quadtune::tune CLI11::CLI11)
target_include_directories(quadtune PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
set_target_properties(quadtune PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
# The commit of the checkout at configure time, recorded in tuned gain sets.
execute_process(COMMAND git rev-parse --short=12 HEAD WORKING_DIRECTORY ${QUADTUNE_SOURCE_DIR}
                OUTPUT_VARIABLE QUADTUNE_GIT_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT QUADTUNE_GIT_COMMIT)
  set(QUADTUNE_GIT_COMMIT unknown)
endif()
target_compile_definitions(quadtune PRIVATE QUADTUNE_VERSION="${PROJECT_VERSION}" QUADTUNE_GIT_COMMIT="${QUADTUNE_GIT_COMMIT}")

# Deployment: `cmake --install` puts the runtime library, its headers and a package config under
# the prefix; another project then uses find_package(quadtune CONFIG) and quadtune::runtime.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
set_target_properties(quadtune_runtime PROPERTIES EXPORT_NAME runtime)
install(TARGETS quadtune_runtime EXPORT quadtuneTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${QUADTUNE_SOURCE_DIR}/include/quadtune/runtime DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/quadtune)
install(FILES ${QUADTUNE_SOURCE_DIR}/include/quadtune/io/gain_set_file.hpp ${QUADTUNE_SOURCE_DIR}/include/quadtune/io/strict_json.hpp
              ${QUADTUNE_SOURCE_DIR}/include/quadtune/io/rotor_json.hpp
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/quadtune/io)
install(EXPORT quadtuneTargets NAMESPACE quadtune:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/quadtune)
configure_package_config_file(${QUADTUNE_SOURCE_DIR}/cmake/quadtuneConfig.cmake.in
                              ${CMAKE_CURRENT_BINARY_DIR}/quadtuneConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/quadtune)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/quadtuneConfigVersion.cmake
                                 VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/quadtuneConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/quadtuneConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/quadtune)
