# Benchmarks (Google Benchmark) and bench commands: speed goals live here, never in timed unit tests.
function(quadtune_bench name)
  add_executable(${name} ${ARGN})
  target_compile_definitions(${name} PRIVATE QUADTUNE_SOURCE_DIR="${QUADTUNE_SOURCE_DIR}")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
endfunction()

quadtune_bench(bench_plant bench_plant.cc)
target_link_libraries(bench_plant PRIVATE quadtune::io benchmark::benchmark_main)
quadtune_bench(bench_tune bench_tune.cc)
target_link_libraries(bench_tune PRIVATE quadtune::io benchmark::benchmark_main)
quadtune_bench(optimizer_race optimizer_race.cc)
target_link_libraries(optimizer_race PRIVATE quadtune::io)
