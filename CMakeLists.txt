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

add_compile_options(-Wall -Wextra -Wpedantic)
# GCC 12 at -O3 reports false -Wrestrict overlaps inside libstdc++'s
# std::string assignment (GCC bug 105329, fixed in GCC 13); every other
# warning stays on.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  add_compile_options(-Wno-restrict)
endif()
if(MRTASIM_WERROR)
  add_compile_options(-Werror)
endif()
if(MRTASIM_SANITIZE)
  add_compile_options(-fsanitize=${MRTASIM_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${MRTASIM_SANITIZE})
endif()

# Everything runnable lands in one directory, so the tool finds the plugins
# next to itself (the first entry of the plugin search path).
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
# One RUNPATH for the build and the install: only the absolute folders of
# the libraries linked from outside the system's (e.g. Open MPI's). Without
# this, CMake pads the build tree's RUNPATH with an empty entry (room for the
# install step to rewrite it), and an empty entry makes the loader search the
# current directory. tests/cli (case `runpath`) reads every RUNPATH.
set(CMAKE_BUILD_WITH_INSTALL_RPATH ON)
set(CMAKE_INSTALL_RPATH_USE_LINK_PATH ON)

find_package(Boost 1.74 REQUIRED COMPONENTS program_options)
find_package(fmt REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)

include(GNUInstallDirs)
set(MRTASIM_PLUGIN_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/mrtasim/plugins)

add_subdirectory(core)
add_subdirectory(plugins)
add_subdirectory(tools)

if(MRTASIM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(MRTASIM_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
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
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/mrtasim)
install(DIRECTORY scenarios/ DESTINATION ${CMAKE_INSTALL_DATADIR}/mrtasim/scenarios)
install(PROGRAMS tools/plot/report.py DESTINATION ${CMAKE_INSTALL_DATADIR}/mrtasim/plot)
# report.py is a thin entry script; its code is the package beside it.
install(DIRECTORY tools/plot/mrtasim_report DESTINATION ${CMAKE_INSTALL_DATADIR}/mrtasim/plot
        FILES_MATCHING PATTERN "*.py" PATTERN "__pycache__" EXCLUDE)
install(DIRECTORY third_party_notices/ DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/mrtasim/third_party_notices)
