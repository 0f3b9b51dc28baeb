find_package(doctest REQUIRED)
include(doctest)

# Every tests/unit/test_*.cpp is one translation unit of the unit-test
# binary; CTest sees each doctest case as its own test.
file(GLOB MRTASIM_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_*.cpp)
add_executable(mrtasim_tests main.cpp ${MRTASIM_TEST_SOURCES})
target_link_libraries(mrtasim_tests PRIVATE mrtasim_core doctest::doctest)
target_include_directories(mrtasim_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(mrtasim_tests PRIVATE
  MRTASIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  MRTASIM_FIXTURE_DIR="${CMAKE_CURRENT_BINARY_DIR}/fixtures"
  MRTASIM_PLUGIN_BUILD_DIR="${MRTASIM_PLUGIN_BUILD_DIR}")
target_compile_options(mrtasim_tests PRIVATE ${MRTASIM_WARNINGS})
# The tests load the in-tree plugins and the fixtures.
add_dependencies(mrtasim_tests mrta_local mrta_auction mrta_pauction mrta_central)
target_link_libraries(mrtasim_tests PRIVATE mrtasim_nn)
add_dependencies(mrtasim_tests mrta_dqn)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/fixtures/CMakeLists.txt)
  add_subdirectory(fixtures)
  add_dependencies(mrtasim_tests mrtasim_fixtures)
endif()
# CTest's discovery splits a test name at ';' (a CMake list separator): such
# a case would be registered under a name that matches nothing, run no
# assertion and still pass. Refuse the name instead.
foreach(source IN LISTS MRTASIM_TEST_SOURCES)
  file(STRINGS ${source} bad_names REGEX "TEST_CASE\\(\"[^\"]*;")
  if(bad_names)
    message(FATAL_ERROR "${source}: a doctest case name contains ';', which CTest cannot run: "
                        "${bad_names}")
  endif()
endforeach()
doctest_discover_tests(mrtasim_tests)

# Golden runs (CTest runs the tool itself on a pinned scenario and seed).
add_subdirectory(golden)

# Command-line tests.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/cli/CMakeLists.txt)
  add_subdirectory(cli)
endif()

# The figure tool (tools/plot/report.py).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/plot/CMakeLists.txt)
  add_subdirectory(plot)
endif()

# toml++ is pinned to its compiled library (core/src/base/toml.hpp): including it
# in the header-only form, explicitly or by default, stops the compilation.
get_target_property(toml_includes tomlplusplus::tomlplusplus INTERFACE_INCLUDE_DIRECTORIES)
list(REMOVE_ITEM toml_includes ${CMAKE_CXX_IMPLICIT_INCLUDE_DIRECTORIES})
list(TRANSFORM toml_includes PREPEND -I)
foreach(form IN ITEMS explicit default)
  set(definition)
  if(form STREQUAL "explicit")
    set(definition -DTOML_HEADER_ONLY=1)
  endif()
  add_test(NAME toml_pin.${form}
           COMMAND ${CMAKE_CXX_COMPILER} -std=c++20 -fsyntax-only ${definition} ${toml_includes}
                   -x c++ ${PROJECT_SOURCE_DIR}/core/src/base/toml.hpp)
  set_tests_properties(toml_pin.${form} PROPERTIES
                       PASS_REGULAR_EXPRESSION "must link the compiled toml\\+\\+ library")
endforeach()

# The libFuzzer targets (tests/fuzz, a clang project of its own): built, then
# each run for a bounded number of inputs over its corpus (fuzz_test.sh);
# skipped (77) without clang++ or libFuzzer. Only in builds without
# sanitizers: the fuzzers bring their own, so the asan workflow does not
# build them a second time.
if(NOT MRTASIM_SANITIZE)
  find_program(BASH_EXECUTABLE bash REQUIRED)
  find_program(MRTASIM_FUZZ_CXX NAMES clang++ clang++-14 DOC "clang++ for tests/fuzz")
  set(fuzz_driver ${BASH_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/fuzz_test.sh)
  set(fuzz_build ${CMAKE_CURRENT_BINARY_DIR}/fuzz)
  add_test(NAME fuzz.build COMMAND ${fuzz_driver} build ${fuzz_build} ${CMAKE_COMMAND}
                                   ${CMAKE_GENERATOR} ${MRTASIM_FUZZ_CXX})
  set_tests_properties(fuzz.build PROPERTIES LABELS fuzz FIXTURES_SETUP fuzz_build
                                             SKIP_RETURN_CODE 77 TIMEOUT 1200)
  # Inputs per target: 3 to 15 s of one core each (about 50 s in all); 30 s
  # at most, then libFuzzer stops and the test passes. The seed is fixed, so
  # a run repeats the same inputs.
  foreach(target_runs IN ITEMS scenario:20000 trace:20000 model_file:40000 sweep_spec:6000
                             workload:20000 claims:15000)
    string(REPLACE ":" ";" target_runs ${target_runs})
    list(GET target_runs 0 target)
    list(GET target_runs 1 runs)
    add_test(NAME fuzz.${target} COMMAND ${fuzz_driver} run ${fuzz_build} ${target} ${runs} 30)
    set_tests_properties(fuzz.${target} PROPERTIES LABELS fuzz FIXTURES_REQUIRED fuzz_build
                                                   SKIP_RETURN_CODE 77 TIMEOUT 300)
  endforeach()
endif()

# No layer of the library calls a function a higher layer defines
# (docs/architecture.md, "Layers"): read from the object files.
find_program(MRTASIM_NM NAMES nm REQUIRED)
find_package(Python3 REQUIRED COMPONENTS Interpreter)
set(layer_arguments "")
foreach(layer IN LISTS MRTASIM_LAYERS)
  list(APPEND layer_arguments "${layer}=$<JOIN:$<TARGET_OBJECTS:mrtasim_${layer}>,:>")
endforeach()
add_test(NAME layers.no_upward_calls
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/layers/check_layers.py
                 ${MRTASIM_NM} ${layer_arguments})

# The Python package's tests (python/tests, pytest), one CTest test per
# file, with the build's package on PYTHONPATH. Skipped (77) without pytest.
if(MRTASIM_PYTHON)
  find_program(BASH_EXECUTABLE bash REQUIRED)
  file(GLOB MRTASIM_PYTEST_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/python/tests/test_*.py)
  foreach(file IN LISTS MRTASIM_PYTEST_FILES)
    get_filename_component(name ${file} NAME_WE)
    string(REGEX REPLACE "^test_" "" name ${name})
    add_test(NAME python.${name}
             COMMAND ${BASH_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/python_test.sh
                     ${Python3_EXECUTABLE} ${file})
    set_tests_properties(python.${name} PROPERTIES
      SKIP_RETURN_CODE 77 TIMEOUT 600 LABELS python
      ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;MRTASIM_SOURCE_DIR=${PROJECT_SOURCE_DIR};MRTASIM_TOOL=$<TARGET_FILE:mrtasim_tool>;MRTASIM_FIXTURE_DIR=${CMAKE_CURRENT_BINARY_DIR}/fixtures")
  endforeach()
endif()
