# The libFuzzer targets: a project of its own, built with clang (libFuzzer
# and -fsanitize=fuzzer are clang's), from the core sources it needs. The
# main build configures, builds and runs it through CTest (label `fuzz`,
# fuzz_test.sh); to fuzz by hand:
#
#   cmake -S tests/fuzz -B build/fuzz -G Ninja -DCMAKE_CXX_COMPILER=clang++
#   cmake --build build/fuzz
#   build/fuzz/fuzz_scenario -dict=tests/fuzz/dict/scenario.dict NEW_DIR tests/fuzz/corpus/scenario
cmake_minimum_required(VERSION 3.25)
project(mrtasim_fuzz LANGUAGES CXX)

if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "tests/fuzz needs clang++ (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
# Debug, so that Eigen's and libstdc++'s own checks stay on (no NDEBUG),
# optimised a little (-O1 below) for speed.
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Debug CACHE STRING "Build type" FORCE)
endif()

set(MRTASIM_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../..)
find_package(fmt REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)

# Every object is instrumented for coverage and checked by ASan and UBSan;
# a UBSan report aborts, so libFuzzer records it as a crash.
set(sanitizers -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
add_compile_options(-O1 -g -D_GLIBCXX_ASSERTIONS -Wall -Wextra -Wpedantic -Werror ${sanitizers}
                    -fsanitize=fuzzer-no-link)
add_link_options(${sanitizers})

# The readers under test, compiled as in the main build (with the compiled
# toml++ library, cmake/toml_pin.cmake).
add_library(fuzz_core STATIC
  ${MRTASIM_ROOT}/core/src/scenario/scenario.cpp
  ${MRTASIM_ROOT}/core/src/scenario/scenario_rules.cpp
  ${MRTASIM_ROOT}/core/src/scenario/workload_keys.cpp
  ${MRTASIM_ROOT}/core/src/scenario/mobility_keys.cpp
  ${MRTASIM_ROOT}/core/src/scenario/gpu_keys.cpp
  ${MRTASIM_ROOT}/core/src/kernel/trace.cpp
  ${MRTASIM_ROOT}/core/src/kernel/workload.cpp
  ${MRTASIM_ROOT}/core/src/base/errors.cpp
  ${MRTASIM_ROOT}/core/src/base/input_file.cpp
  ${MRTASIM_ROOT}/core/src/base/csv.cpp
  ${MRTASIM_ROOT}/core/src/engine/sweep_spec.cpp
  # The claims file and its verdicts (not claims_study.cpp: the study runs
  # the engine, which the target does not need).
  ${MRTASIM_ROOT}/core/src/claims/claim_expression.cpp
  ${MRTASIM_ROOT}/core/src/claims/claims_file.cpp
  ${MRTASIM_ROOT}/core/src/claims/claim_judge.cpp
  ${MRTASIM_ROOT}/core/src/results/aggregation.cpp
  ${MRTASIM_ROOT}/core/src/results/stats.cpp
  ${MRTASIM_ROOT}/core/src/results/metric_registry.cpp)
target_include_directories(fuzz_core PUBLIC ${MRTASIM_ROOT}/core/include
                           ${MRTASIM_ROOT}/core/src/base ${MRTASIM_ROOT}/core/src/scenario
                           ${MRTASIM_ROOT}/core/src/kernel ${MRTASIM_ROOT}/core/src/engine
                           ${MRTASIM_ROOT}/core/src/claims ${MRTASIM_ROOT}/core/src/results
                           ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(fuzz_core PUBLIC fmt::fmt)
include(${MRTASIM_ROOT}/cmake/toml_pin.cmake)
mrtasim_pin_compiled_toml(fuzz_core)

file(READ ${CMAKE_CURRENT_SOURCE_DIR}/trace_scenario.toml MRTASIM_FUZZ_TRACE_SCENARIO)
configure_file(trace_scenario.hpp.in trace_scenario.hpp @ONLY)

foreach(target IN ITEMS scenario trace model_file sweep_spec workload claims)
  add_executable(fuzz_${target} ${target}.cpp)
  target_link_libraries(fuzz_${target} PRIVATE fuzz_core)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
endforeach()
target_include_directories(fuzz_model_file PRIVATE ${MRTASIM_ROOT}/plugins/dqn)
target_link_libraries(fuzz_model_file PRIVATE Eigen3::Eigen)
# Exact square roots, as in the plugin (plugins/dqn/CMakeLists.txt).
target_compile_definitions(fuzz_model_file PRIVATE EIGEN_FAST_MATH=0)
