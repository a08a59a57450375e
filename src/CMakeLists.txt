# Layers, each a library of its own:
#   runtime  the deployable controller (Eigen + nlohmann-json only)
#   sim      plant, integrators, references, scenarios, simulator, file formats (adds SUNDIALS)
#   the quadtune command line
add_library(quadtune_runtime INTERFACE)
add_library(quadtune::runtime ALIAS quadtune_runtime)
target_include_directories(quadtune_runtime INTERFACE
  $<BUILD_INTERFACE:${QUADTUNE_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(quadtune_runtime INTERFACE Eigen3::Eigen nlohmann_json::nlohmann_json)
target_compile_features(quadtune_runtime INTERFACE cxx_std_17)

add_library(quadtune_sim)
add_library(quadtune::sim ALIAS quadtune_sim)
target_link_libraries(quadtune_sim PUBLIC quadtune::runtime PRIVATE SUNDIALS::cvode)
# plant and integrators
target_sources(quadtune_sim PRIVATE
  plant/airframe.cc
  sim/integrator.cc
  sim/cvode_integrator.cc
  sim/open_loop.cc
)
# file formats
target_sources(quadtune_sim PRIVATE
  io/strict_json.cc
  io/airframe_file.cc
  io/csv.cc
  io/output_files.cc
)
# references and scenarios

add_executable(quadtune
  cli/main.cc
  cli/simulate_command.cc
)
target_link_libraries(quadtune PRIVATE quadtune::sim CLI11::CLI11)
target_include_directories(quadtune PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
set_target_properties(quadtune PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
