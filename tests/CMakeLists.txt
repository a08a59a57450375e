include(GoogleTest)

# quadtune_test(<name> <source>... [LAYER <layer>] [LIBS <lib>...]): one GoogleTest binary, each TEST a
# ctest test, linked with quadtune::<layer> (default: report, the top library layer).
# The checkout's path is compiled into tests/source_dir.cc alone (test::source_dir()).
add_library(quadtune_test_source_dir STATIC source_dir.cc)
target_compile_definitions(quadtune_test_source_dir PRIVATE QUADTUNE_SOURCE_DIR="${QUADTUNE_SOURCE_DIR}")

function(quadtune_test name)
  cmake_parse_arguments(ARG "" "LAYER" "LIBS" ${ARGN})
  if(NOT ARG_LAYER)
    set(ARG_LAYER report)
  endif()
  add_executable(${name} ${ARG_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE quadtune::${ARG_LAYER} GTest::gtest_main quadtune_test_source_dir ${ARG_LIBS})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

quadtune_test(test_plant_physics plant/test_plant_physics.cc)
quadtune_test(test_plant_scalars plant/test_plant_scalars.cc LIBS Ceres::ceres)
quadtune_test(test_rotor_aerodynamics plant/test_rotor_aerodynamics.cc LIBS Ceres::ceres)
quadtune_test(test_integrators sim/test_integrators.cc)
quadtune_test(test_open_loop sim/test_open_loop.cc)
quadtune_test(test_airframe_file io/test_airframe_file.cc)
quadtune_test(test_csv io/test_csv.cc)
quadtune_test(test_problem_file io/test_problem_file.cc)
quadtune_test(test_strict_json core/test_strict_json.cc LAYER core)
quadtune_test(test_json_format core/test_json_format.cc)
quadtune_test(test_reference sim/test_reference.cc LAYER sim)
quadtune_test(test_reference_json io/test_reference_json.cc LAYER io)
quadtune_test(test_flat_references sim/test_flat_references.cc)
quadtune_test(test_scenario sim/test_scenario.cc)
quadtune_test(test_disturbances sim/test_disturbances.cc)
quadtune_test(test_world sim/test_world.cc)
quadtune_test(test_initial_state sim/test_initial_state.cc)
quadtune_test(test_flight_faults sim/test_flight_faults.cc)
quadtune_test(test_requirements sim/test_requirements.cc LAYER sim)
quadtune_test(test_parallel_for sim/test_parallel_for.cc LAYER sim)
quadtune_test(test_window_metrics sim/test_window_metrics.cc)
quadtune_test(test_step_metrics sim/test_step_metrics.cc LAYER sim)
quadtune_test(test_validation_files io/test_validation_files.cc LAYER io)
quadtune_test(test_output_files io/test_output_files.cc LAYER io)
quadtune_test(test_flight_files io/test_flight_files.cc LAYER io)
quadtune_test(test_figures report/test_figures.cc)
quadtune_test(test_validation_report report/test_validation_report.cc)

# The command line: exit status 2 and nothing written on bad input; a replay writes its files.
add_test(NAME cli_simulate COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_simulate_cli.sh $<TARGET_FILE:quadtune>
         ${QUADTUNE_SOURCE_DIR})
# validate and merge: the same bytes on any thread count and from merged shards; exit 1 on a failed
# requirement, 2 on bad input.
add_test(NAME cli_validate COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_validate_cli.sh $<TARGET_FILE:quadtune>
         ${QUADTUNE_SOURCE_DIR})
add_test(NAME cli_compare COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_compare_cli.sh $<TARGET_FILE:quadtune>
         ${QUADTUNE_SOURCE_DIR})
add_test(NAME cli_tune COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_tune_cli.sh $<TARGET_FILE:quadtune>
         ${QUADTUNE_SOURCE_DIR})
# robust: rounds on held-out check draws, the same bytes on threads and MPI ranks, validate's verdict.
add_test(NAME cli_robust COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_robust_cli.sh $<TARGET_FILE:quadtune>
         ${QUADTUNE_SOURCE_DIR})
# Output directories checked before any work and replaced whole; Ctrl-C, SIGTERM and --resume.
add_test(NAME cli_output_dir COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_output_dir_cli.sh $<TARGET_FILE:quadtune>
         ${QUADTUNE_SOURCE_DIR})
add_test(NAME cli_interrupt COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_interrupt_cli.sh $<TARGET_FILE:quadtune>
         ${QUADTUNE_SOURCE_DIR})
add_test(NAME cli_schema COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_schema_cli.sh $<TARGET_FILE:quadtune>
         ${QUADTUNE_SOURCE_DIR})
quadtune_test(test_closed_loop sim/test_closed_loop.cc)
quadtune_test(test_controller_runtime runtime/test_controller_runtime.cc LIBS Ceres::ceres)
# One step of every law by hand; linked with the runtime layer only, so it rebuilds in seconds
# (scripts/mutate_laws.py rebuilds it once per planted mutant).
quadtune_test(test_law_equations runtime/test_law_equations.cc LAYER runtime)
quadtune_test(test_flatness runtime/test_flatness.cc LAYER runtime)
quadtune_test(test_se3_law runtime/test_se3_law.cc LAYER runtime)
quadtune_test(test_smooth runtime/test_smooth.cc LIBS Ceres::ceres)
quadtune_test(test_gain_set_file runtime/test_gain_set_file.cc)
quadtune_test(test_tuning tune/test_tuning.cc LIBS quadtune::tune Ceres::ceres)
quadtune_test(test_jet_cost tune/test_jet_cost.cc LIBS quadtune::tune Ceres::ceres)
quadtune_test(test_risk_measure tune/test_risk_measure.cc LIBS quadtune::tune)
quadtune_test(test_robust workflow/test_robust.cc LIBS quadtune::workflow)
quadtune_test(test_margins workflow/test_margins.cc LIBS quadtune::workflow)
quadtune_test(test_shipped_results tune/test_shipped_results.cc LIBS quadtune::tune)

# Deployment: the installed runtime package serves a project of its own.
set(QUADTUNE_CONSUMER_FLAGS "")
if(QUADTUNE_SANITIZE)  # the installed runtime is instrumented: so must the consumer be
  set(QUADTUNE_CONSUMER_FLAGS "-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer")
endif()
add_test(NAME deploy_runtime_package COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/deploy/test_install.sh ${CMAKE_BINARY_DIR}
         ${QUADTUNE_SOURCE_DIR} "${QUADTUNE_CONSUMER_FLAGS}")

# Architecture: no layer includes a header of a layer above it (and the checker catches a planted one).
# Debian's interpreter first: python3-jsonschema (scripts/setup.sh) is installed for it, whatever
# other python3 comes first on PATH.
if(EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME architecture_layers COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/architecture/check_layers.py
         ${QUADTUNE_SOURCE_DIR})
add_test(NAME architecture_layers_self_test COMMAND Python3::Interpreter
         ${CMAKE_CURRENT_SOURCE_DIR}/architecture/check_layers.py ${QUADTUNE_SOURCE_DIR} --self-test)

# No function in src/ is longer than 80 lines (and the checker catches a planted one of 81).
add_test(NAME architecture_function_length COMMAND Python3::Interpreter
         ${CMAKE_CURRENT_SOURCE_DIR}/architecture/check_function_length.py ${QUADTUNE_SOURCE_DIR} --limit 80)
add_test(NAME architecture_function_length_self_test COMMAND Python3::Interpreter
         ${CMAKE_CURRENT_SOURCE_DIR}/architecture/check_function_length.py ${QUADTUNE_SOURCE_DIR} --limit 80 --self-test)

set(isa_flags)
if(QUADTUNE_JET_AVX2 AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND NOT QUADTUNE_SANITIZE)
  set(isa_flags --expect-avx)
endif()
add_test(NAME architecture_isa_isolation COMMAND Python3::Interpreter
         ${CMAKE_CURRENT_SOURCE_DIR}/architecture/check_isa_isolation.py ${CMAKE_BINARY_DIR} ${isa_flags})
add_test(NAME architecture_isa_isolation_self_test COMMAND Python3::Interpreter
         ${CMAKE_CURRENT_SOURCE_DIR}/architecture/check_isa_isolation.py ${CMAKE_BINARY_DIR} --self-test)
# Every citation of README.md's sections and docs/*.md's numbered sections points at one that exists.
add_test(NAME architecture_doc_citations COMMAND Python3::Interpreter
         ${CMAKE_CURRENT_SOURCE_DIR}/architecture/check_doc_citations.py ${QUADTUNE_SOURCE_DIR})
add_test(NAME architecture_doc_citations_self_test COMMAND Python3::Interpreter
         ${CMAKE_CURRENT_SOURCE_DIR}/architecture/check_doc_citations.py ${QUADTUNE_SOURCE_DIR} --self-test)
add_test(NAME architecture_startup_libraries COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/architecture/check_startup_libraries.sh
         $<TARGET_FILE:quadtune> ${QUADTUNE_STATIC_SOLVERS})

# Schemas: each checked-in schema is what `quadtune schema` generates from its loader's format
# table; every shipped file validates against its schema (python3-jsonschema, draft 2020-12); and
# every range a schema states on a shipped value is probed at and just beyond its bounds against both
# the schema and the loader (quadtune schema --check).
foreach(format airframe gainset problem disturbance_set requirements)
  add_test(NAME schema_generated_${format} COMMAND Python3::Interpreter
           ${CMAKE_CURRENT_SOURCE_DIR}/schemas/check_generated.py ${QUADTUNE_SOURCE_DIR} $<TARGET_FILE:quadtune> ${format})
endforeach()
add_test(NAME schemas_shipped_files COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/schemas/check_schemas.py
         ${QUADTUNE_SOURCE_DIR} $<TARGET_FILE:quadtune>)

# Export: headers written by `quadtune export --format cpp-header` from shipped gain sets (forced: the
# build has no validation record). Each compiles alone, with nothing but the standard library, under
# -Wall -Wextra -Wpedantic -Werror in C++17 and C++20 (a build failure if not), and test_exported_headers
# loads them into the runtime and flies them against the JSON.
set(EXPORTED_DIR ${CMAKE_CURRENT_BINARY_DIR}/exported)
set(EXPORTED_HEADERS)
foreach(spec "paper_double:paper:double" "paper_float:paper:float" "crazyflie2_circle_double:crazyflie2_circle:double"
             "crazyflie2_circle_se3_double:crazyflie2_circle_se3:double")
  string(REPLACE ":" ";" parts ${spec})
  list(GET parts 0 header_name)
  list(GET parts 1 result)
  list(GET parts 2 scalar)
  add_custom_command(OUTPUT ${EXPORTED_DIR}/${header_name}.hpp
    COMMAND ${CMAKE_COMMAND} -E remove -f ${EXPORTED_DIR}/${header_name}.hpp
    COMMAND $<TARGET_FILE:quadtune> export --gains ${QUADTUNE_SOURCE_DIR}/results/${result}/gains.json --format cpp-header
            --scalar ${scalar} --namespace ${header_name} --force --quiet --out ${EXPORTED_DIR}/${header_name}.hpp
    DEPENDS quadtune ${QUADTUNE_SOURCE_DIR}/results/${result}/gains.json
    COMMENT "quadtune export: ${header_name}.hpp")
  list(APPEND EXPORTED_HEADERS ${EXPORTED_DIR}/${header_name}.hpp)
endforeach()
add_custom_target(exported_headers DEPENDS ${EXPORTED_HEADERS})
foreach(standard 17 20)
  add_library(exported_headers_alone_cxx${standard} OBJECT export/compile_alone.cc)
  add_dependencies(exported_headers_alone_cxx${standard} exported_headers)
  target_include_directories(exported_headers_alone_cxx${standard} PRIVATE ${EXPORTED_DIR})
  set_target_properties(exported_headers_alone_cxx${standard} PROPERTIES CXX_STANDARD ${standard}
                        CXX_STANDARD_REQUIRED ON CXX_EXTENSIONS OFF)
  target_compile_options(exported_headers_alone_cxx${standard} PRIVATE -Wall -Wextra -Wpedantic -Werror)
endforeach()
quadtune_test(test_exported_headers export/test_exported_headers.cc)
add_dependencies(test_exported_headers exported_headers exported_headers_alone_cxx17 exported_headers_alone_cxx20)
target_include_directories(test_exported_headers PRIVATE ${EXPORTED_DIR})
quadtune_test(test_odd_ratios tune/test_odd_ratios.cc LAYER tune)
add_test(NAME cli_export COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_export_cli.sh $<TARGET_FILE:quadtune>
         ${QUADTUNE_SOURCE_DIR})

# The tests that start `mpirun` run one at a time: cli_tune's Ctrl-C under mpirun lost its journal
# now and then (4 of 7 full runs here) when cli_validate, whose Ctrl-C under mpirun ends its job,
# ran beside it; one at a time it has not failed since.
set_tests_properties(cli_validate cli_tune cli_robust PROPERTIES RESOURCE_LOCK mpirun)

# Sanitized build (docs/testing.md §3.1): the tests that start `mpirun` run with LeakSanitizer off,
# because Open MPI's MPI_Init keeps allocations of its own to the end of the process (reported as
# leaks that are not quadtune's). Address and UB checks stay on for them.
if(QUADTUNE_SANITIZE)
  set_tests_properties(cli_validate cli_tune PROPERTIES ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
endif()
