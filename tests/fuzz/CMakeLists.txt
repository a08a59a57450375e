# libFuzzer harnesses, one per input loader (docs/testing.md §3.2). Built only with
# -DQUADTUNE_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++-14 in a build directory of their own
# (scripts/fuzz.sh: build-fuzz); the libraries they link are instrumented by the top-level
# QUADTUNE_FUZZ block. Each harness treats InputError as the loader's normal answer to bad bytes:
# any other exception, a crash, a sanitizer report, a leak or a timeout is a finding.
set(QUADTUNE_FUZZ_TARGETS)
function(quadtune_fuzzer name layer)
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE quadtune::${layer})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  # Relative paths inside a fuzzed problem file resolve against a scratch copy of problems/.
  target_compile_definitions(${name} PRIVATE QUADTUNE_SOURCE_DIR="${QUADTUNE_SOURCE_DIR}")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
  list(APPEND QUADTUNE_FUZZ_TARGETS ${name})
  set(QUADTUNE_FUZZ_TARGETS ${QUADTUNE_FUZZ_TARGETS} PARENT_SCOPE)
endfunction()

quadtune_fuzzer(fuzz_airframe io)
quadtune_fuzzer(fuzz_problem io)
quadtune_fuzzer(fuzz_gain_set runtime)
quadtune_fuzzer(fuzz_disturbance_set io)
quadtune_fuzzer(fuzz_requirements io)
quadtune_fuzzer(fuzz_rotor_commands_csv io)
quadtune_fuzzer(fuzz_reference_csv io)
quadtune_fuzzer(fuzz_shard io)
quadtune_fuzzer(fuzz_journal io)
add_custom_target(fuzzers DEPENDS ${QUADTUNE_FUZZ_TARGETS})
