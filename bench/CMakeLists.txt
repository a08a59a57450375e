# Benchmarks (Google Benchmark): speed goals live here, never in timed unit tests.
add_executable(bench_plant bench_plant.cc)
target_link_libraries(bench_plant PRIVATE quadtune::sim benchmark::benchmark_main)
target_compile_definitions(bench_plant PRIVATE QUADTUNE_SOURCE_DIR="${QUADTUNE_SOURCE_DIR}")
set_target_properties(bench_plant PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
