# The policy ABI: headers only, the one thing plugins build against.
add_library(mrtasim_policy INTERFACE)
add_library(mrtasim::policy ALIAS mrtasim_policy)
target_include_directories(mrtasim_policy INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(mrtasim_policy INTERFACE cxx_std_20)
# Without this, GCC marks inline statics (e.g. from std::to_string) as
# STB_GNU_UNIQUE and glibc then never unloads the plugin library.
target_compile_options(mrtasim_policy INTERFACE $<$<CXX_COMPILER_ID:GNU>:-fno-gnu-unique>)
set_target_properties(mrtasim_policy PROPERTIES EXPORT_NAME policy)
install(TARGETS mrtasim_policy EXPORT mrtasimTargets)
install(DIRECTORY include/mrta DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

file(RELATIVE_PATH MRTASIM_PLUGIN_DIR_FROM_BINARY
  ${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR} ${CMAKE_INSTALL_PREFIX}/${MRTASIM_PLUGIN_INSTALL_DIR})
file(RELATIVE_PATH MRTASIM_PLOT_SCRIPT_FROM_BINARY
  ${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR} ${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_DATADIR}/mrtasim/plot/report.py)
configure_file(src/version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/version.hpp @ONLY)

# The simulator itself: kernel, world, mechanics, scenario, trace, metrics,
# plugin loader. Private headers; the tools and tests link it statically.
add_library(mrtasim_core STATIC
  src/kernel.cpp
  src/scenario.cpp
  src/input_file.cpp
  src/memory_estimate.cpp
  src/trace.cpp
  src/world.cpp
  src/metrics.cpp
  src/plugin.cpp
  src/simulation.cpp
  src/isolation.cpp
  src/output.cpp
  src/stats.cpp
  src/sweep_spec.cpp
  src/sweep.cpp
  src/file_lock.cpp
  src/csv.cpp
  src/child_call.cpp)
target_include_directories(mrtasim_core PUBLIC src ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(mrtasim_core PUBLIC mrtasim_policy fmt::fmt Boost::headers ${CMAKE_DL_LIBS})
include(${PROJECT_SOURCE_DIR}/cmake/toml_pin.cmake)
mrtasim_pin_compiled_toml(mrtasim_core)
