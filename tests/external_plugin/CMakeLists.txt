# An out-of-tree allocator plugin, built against an installed mrtasim only
# (tests/cli: the `cli.external_plugin` test configures and builds this).
cmake_minimum_required(VERSION 3.25)
project(mrtasim_external_plugin LANGUAGES CXX)

find_package(mrtasim REQUIRED)
# The package also tells where the installed plugins live.
if(NOT IS_DIRECTORY "${MRTASIM_PLUGIN_DIR}")
  message(FATAL_ERROR "MRTASIM_PLUGIN_DIR is not a directory: '${MRTASIM_PLUGIN_DIR}'")
endif()

mrtasim_add_plugin(external external.cpp)
