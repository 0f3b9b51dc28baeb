# An out-of-tree program built against an installed mrtasim only, with
# find_package(mrtasim): the example of docs/api.md (tests/cli, case
# `external_program`, configures, builds and runs it).
cmake_minimum_required(VERSION 3.25)
project(mrtasim_external_program LANGUAGES CXX)

find_package(mrtasim REQUIRED)

add_executable(baseline_table baseline_table.cpp)
target_link_libraries(baseline_table PRIVATE mrtasim::mrtasim)
