# Command-line tests: CTest runs the built tool through cli_test.sh, one
# named test per case (see the cases in cli_test.sh).
find_program(BASH_EXECUTABLE bash REQUIRED)
set(cli_driver ${BASH_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:mrtasim_tool>)

foreach(case IN ITEMS help version usage_errors check_baseline allocator_names input_files
                      set_invalid trace_roundtrip determinism plugins replications
                      jobs_invariance replications_bad seeds names unlisted_tables exit_codes
                      param_limits state_keys isolation_identical memory determinism_save
                      workload_run mobility gpu)
  add_test(NAME cli.${case} COMMAND ${cli_driver} ${case})
endforeach()
# `mrtasim sweep` (sweep_test.sh); mpi is skipped (77) without MPI.
set(sweep_driver ${BASH_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/sweep_test.sh $<TARGET_FILE:mrtasim_tool>)
# mpi also runs the crash fixture on the ranks when the fixtures are built.
set(mpi_crash_fixture "")
if(TARGET mrtasim_fixtures)
  set(mpi_crash_fixture $<TARGET_FILE:mrtasim_fixture_crash>)
endif()
foreach(case IN ITEMS help dry_run grammar_errors jobs_invariance resume interrupt changed shards
                      two_campaigns mpi)
  set(extra "")
  if(case STREQUAL "mpi")
    set(extra ${mpi_crash_fixture})
  endif()
  add_test(NAME cli.sweep.${case} COMMAND ${sweep_driver} ${case} ${extra})
  set_tests_properties(cli.sweep.${case} PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77)
endforeach()
if(MRTASIM_MPI)
  set_tests_properties(cli.sweep.mpi PROPERTIES
                       ENVIRONMENT "MRTASIM_REQUIRE_MPI=1;MRTASIM_MPIRUN=${MRTASIM_MPIEXEC}")
endif()

# `mrtasim claims` (claims_test.sh).
set(claims_driver ${BASH_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/claims_test.sh $<TARGET_FILE:mrtasim_tool>)
foreach(case IN ITEMS help run_and_reuse jobs_invariance bad_input vary results_dir interrupt)
  add_test(NAME cli.claims.${case} COMMAND ${claims_driver} ${case})
  set_tests_properties(cli.claims.${case} PROPERTIES TIMEOUT 600)
endforeach()
# `mrtasim claims` checked against docs/claims.md alone (claims_spec_test.sh).
set(claims_spec_driver ${BASH_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/claims_spec_test.sh
    $<TARGET_FILE:mrtasim_tool>)
foreach(case IN ITEMS help end_to_end bad_expression bad_file)
  add_test(NAME cli.claims_spec.${case} COMMAND ${claims_spec_driver} ${case})
  set_tests_properties(cli.claims_spec.${case} PROPERTIES TIMEOUT 600)
endforeach()

# Needs python3; skipped (77) without it.
add_test(NAME cli.workload_sample COMMAND ${cli_driver} workload_sample)
set_tests_properties(cli.workload_sample PROPERTIES SKIP_RETURN_CODE 77)

# Needs python3-matplotlib; skipped (77) without it.
add_test(NAME cli.report COMMAND ${cli_driver} report)
set_tests_properties(cli.report PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)

# One test per bad scenario; each file ends in the "# expect:" message.
file(GLOB bad_scenarios CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bad/*.toml)
foreach(file IN LISTS bad_scenarios)
  get_filename_component(stem ${file} NAME_WE)
  add_test(NAME cli.bad.${stem} COMMAND ${cli_driver} bad ${file})
endforeach()

# Runs with the broken-plugin fixtures (tests/fixtures).
if(TARGET mrtasim_fixtures)
  add_test(NAME cli.run_failed
           COMMAND ${cli_driver} run_failed $<TARGET_FILE:mrtasim_fixture_failing>)
  add_test(NAME cli.invalid_actions
           COMMAND ${cli_driver} invalid_actions $<TARGET_FILE:mrtasim_fixture_impossible>)
  add_test(NAME cli.sweep.failed_run
           COMMAND ${sweep_driver} failed_run $<TARGET_FILE:mrtasim_fixture_failing>)
  add_test(NAME cli.determinism_check
           COMMAND ${cli_driver} determinism_check $<TARGET_FILE:mrtasim_fixture_global_state>)
  add_test(NAME cli.allocator_probe
           COMMAND ${cli_driver} allocator_probe $<TARGET_FILE:mrtasim_fixture_create_fails>)
  add_test(NAME cli.plugin_exceptions
           COMMAND ${cli_driver} plugin_exceptions $<TARGET_FILE_DIR:mrtasim_fixture_throws_raw>
                   ${CMAKE_SHARED_MODULE_SUFFIX})
  add_test(NAME cli.stale_turn
           COMMAND ${cli_driver} stale_turn $<TARGET_FILE:mrtasim_fixture_stale_turn>)
  # Plugins that crash, abort or exit (tests/fixtures/crash.c).
  foreach(case IN ITEMS run_crash run_in_process probe_crash probe_static_state)
    add_test(NAME cli.${case} COMMAND ${cli_driver} ${case} $<TARGET_FILE:mrtasim_fixture_crash>)
  endforeach()
  add_test(NAME cli.sweep.crashed_run
           COMMAND ${sweep_driver} crashed_run $<TARGET_FILE:mrtasim_fixture_crash>)
  set_tests_properties(cli.sweep.crashed_run PROPERTIES TIMEOUT 600)
  add_test(NAME cli.plugin_errors
           COMMAND ${cli_driver} plugin_errors $<TARGET_FILE_DIR:mrtasim_fixture_failing>
                   ${CMAKE_SHARED_MODULE_SUFFIX})
endif()

# Every RUNPATH of the build and of an install is absolute (no empty entry).
add_test(NAME cli.runpath COMMAND ${cli_driver} runpath ${PROJECT_BINARY_DIR} ${CMAKE_COMMAND})
set_tests_properties(cli.runpath PROPERTIES TIMEOUT 300)
# policy.hpp refuses, at compile time, a capability member it would not
# register (compiles tests/fixtures/signatures.cpp with the project's compiler).
add_test(NAME cli.capability_signatures
         COMMAND ${cli_driver} capability_signatures ${CMAKE_CXX_COMPILER}
                 ${PROJECT_SOURCE_DIR}/core/include ${PROJECT_SOURCE_DIR}/tests/fixtures/signatures.cpp)

# Install into a temporary prefix, build tests/external_plugin against it and
# run the installed tool with that plugin.
add_test(NAME cli.external_plugin
         COMMAND ${cli_driver} external_plugin ${PROJECT_BINARY_DIR} ${CMAKE_COMMAND}
                 ${CMAKE_GENERATOR} ${CMAKE_CXX_COMPILER})
set_tests_properties(cli.external_plugin PROPERTIES TIMEOUT 300)
# Install into a temporary prefix, build tests/external_program (the
# example of docs/api.md) against it and run it.
# In a sanitizer build the program is built with the same sanitizers: the
# library it links needs their runtime loaded first.
add_test(NAME cli.external_program
         COMMAND ${cli_driver} external_program ${PROJECT_BINARY_DIR} ${CMAKE_COMMAND}
                 ${CMAKE_GENERATOR} ${CMAKE_CXX_COMPILER} "${MRTASIM_SANITIZE}")
set_tests_properties(cli.external_program PROPERTIES TIMEOUT 300)
