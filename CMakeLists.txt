cmake_minimum_required(VERSION 3.25)
project(mrtasim VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Discrete-event simulator for multi-robot processing task allocation")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
# Plugins export only their entry point (docs/plugin-guide.md).
set(CMAKE_CXX_VISIBILITY_PRESET hidden)
set(CMAKE_VISIBILITY_INLINES_HIDDEN ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(MRTASIM_BUILD_TESTS "Build the test suite" ON)
option(MRTASIM_BUILD_BENCH "Build the benchmarks (needs Google Benchmark)" ON)
option(MRTASIM_WERROR "Treat warnings as errors" OFF)
set(MRTASIM_SANITIZE "" CACHE STRING "Sanitizers, e.g. address,undefined")

# Warnings for this project's own targets only (MRTASIM_WARNINGS, set on
# each target): a consumer of the installed package gets none of them.
set(MRTASIM_WARNINGS -Wall -Wextra -Wpedantic)
# GCC 12 at -O3 reports false -Wrestrict overlaps inside libstdc++'s
# std::string assignment (GCC bug 105329, fixed in GCC 13); every other
# warning stays on.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  list(APPEND MRTASIM_WARNINGS -Wno-restrict)
endif()
if(MRTASIM_WERROR)
  list(APPEND MRTASIM_WARNINGS -Werror)
endif()
if(MRTASIM_SANITIZE)
  add_compile_options(-fsanitize=${MRTASIM_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${MRTASIM_SANITIZE})
endif()

include(GNUInstallDirs)
set(MRTASIM_PLUGIN_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/mrtasim/plugins)
# The build tree has the install layout: programs in bin/, the library in
# <libdir>/, the plugins in <libdir>/mrtasim/plugins, where the library
# looks for them (relative to itself) in both.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/${CMAKE_INSTALL_BINDIR})
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR})
set(MRTASIM_PLUGIN_BUILD_DIR ${PROJECT_BINARY_DIR}/${MRTASIM_PLUGIN_INSTALL_DIR})
# One RUNPATH for the build and the install: the programs find libmrtasim
# relative to themselves ($ORIGIN/../<libdir>), plus the absolute folders of
# the libraries linked from outside the system's (e.g. Open MPI's). Without
# this, CMake pads the build tree's RUNPATH with an empty entry (room for the
# install step to rewrite it), and an empty entry makes the loader search the
# current directory. tests/cli (case `runpath`) reads every RUNPATH.
file(RELATIVE_PATH MRTASIM_LIBDIR_FROM_BINDIR ${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}
     ${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_LIBDIR})
set(CMAKE_INSTALL_RPATH "$ORIGIN/${MRTASIM_LIBDIR_FROM_BINDIR}")
set(CMAKE_BUILD_WITH_INSTALL_RPATH ON)
set(CMAKE_INSTALL_RPATH_USE_LINK_PATH ON)

find_package(Boost 1.74 REQUIRED COMPONENTS program_options)
find_package(fmt REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)

add_subdirectory(core)
add_subdirectory(plugins)
add_subdirectory(tools)

# The Python package (python/, docs/python.md): on when pybind11 is found
# (Debian: pybind11-dev python3-dev). Debian's own Python by default, whose
# numpy, pandas and pytest the tests use; -DPython3_EXECUTABLE=... for another.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module QUIET)
if(Python3_FOUND AND NOT (DEFINED MRTASIM_PYTHON AND NOT MRTASIM_PYTHON))
  # Only with Python's headers: pybind11's own search would else fail the
  # configure step.
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 CONFIG QUIET)
  # The environment's episodes run on fibers (python/src/environment.cpp).
  find_package(Boost 1.74 QUIET COMPONENTS context)
endif()
# Not in sanitizer builds: an instrumented extension cannot be loaded into
# an uninstrumented interpreter (the sanitizer runtime must come first).
if(Python3_FOUND AND pybind11_FOUND AND Boost_CONTEXT_FOUND AND NOT MRTASIM_SANITIZE)
  set(MRTASIM_PYTHON_DEFAULT ON)
else()
  set(MRTASIM_PYTHON_DEFAULT OFF)
endif()
option(MRTASIM_PYTHON "Build the Python package mrtasim (needs pybind11)" ${MRTASIM_PYTHON_DEFAULT})
if(MRTASIM_PYTHON)
  if(NOT (Python3_FOUND AND pybind11_FOUND AND Boost_CONTEXT_FOUND))
    message(FATAL_ERROR "MRTASIM_PYTHON is ON but Python 3 (with its headers), pybind11 or "
                        "Boost.Context was not found (Debian: pybind11-dev python3-dev "
                        "libboost-context-dev)")
  endif()
  add_subdirectory(python)
endif()
message(STATUS "mrtasim Python package: ${MRTASIM_PYTHON}")

if(MRTASIM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(MRTASIM_BUILD_BENCH)
  # Optional: without Google Benchmark (Debian: libbenchmark-dev) the rest
  # builds and the benchmarks are left out.
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  else()
    message(STATUS "Google Benchmark not found: the benchmarks (bench/) are not built")
  endif()
endif()

# The package third parties build plugins against: find_package(mrtasim).
include(CMakePackageConfigHelpers)
install(EXPORT mrtasimTargets NAMESPACE mrtasim:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/mrtasim)
configure_package_config_file(cmake/mrtasimConfig.cmake.in
  ${PROJECT_BINARY_DIR}/mrtasimConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/mrtasim
  PATH_VARS MRTASIM_PLUGIN_INSTALL_DIR)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/mrtasimConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/mrtasimConfig.cmake ${PROJECT_BINARY_DIR}/mrtasimConfigVersion.cmake
  cmake/mrtasimPlugin.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/mrtasim)
install(DIRECTORY scenarios/ DESTINATION ${CMAKE_INSTALL_DATADIR}/mrtasim/scenarios)
install(PROGRAMS tools/plot/report.py DESTINATION ${CMAKE_INSTALL_DATADIR}/mrtasim/plot)
install(FILES README.md CHANGELOG.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR})
# report.py is a thin entry script; its code is the package beside it.
install(DIRECTORY tools/plot/mrtasim_report DESTINATION ${CMAKE_INSTALL_DATADIR}/mrtasim/plot
        FILES_MATCHING PATTERN "*.py" PATTERN "__pycache__" EXCLUDE)
install(DIRECTORY third_party_notices/ DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/mrtasim/third_party_notices)
