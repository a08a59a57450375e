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
quadtune_bench(compare_se3 compare_se3.cc)
target_link_libraries(compare_se3 PRIVATE quadtune::io)
quadtune_bench(bench_tick bench_tick.cc)
target_link_libraries(bench_tick PRIVATE quadtune::io benchmark::benchmark_main)
quadtune_bench(robust_tune robust_tune.cc)
target_link_libraries(robust_tune PRIVATE quadtune::io)
quadtune_bench(bench_loaders bench_loaders.cc)
target_link_libraries(bench_loaders PRIVATE quadtune::io benchmark::benchmark_main)

if(QUADTUNE_BUILD_TESTS)  # their command lines: tests/cli/test_bench_args.sh
  add_test(NAME cli_bench_args COMMAND ${QUADTUNE_SOURCE_DIR}/tests/cli/test_bench_args.sh $<TARGET_FILE:robust_tune>
           ${QUADTUNE_SOURCE_DIR} $<TARGET_FILE:optimizer_race> $<TARGET_FILE:compare_se3>)
endif()
