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
install(DIRECTORY include/mrta DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} PATTERN "*.in" EXCLUDE)

set(generated ${CMAKE_CURRENT_BINARY_DIR}/generated)
configure_file(include/mrta/version.hpp.in ${generated}/include/mrta/version.hpp @ONLY)
install(FILES ${generated}/include/mrta/version.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/mrta)
file(RELATIVE_PATH MRTASIM_PLUGIN_DIR_FROM_LIBRARY
  ${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_LIBDIR} ${CMAKE_INSTALL_PREFIX}/${MRTASIM_PLUGIN_INSTALL_DIR})
configure_file(src/version.hpp.in ${generated}/private/version.hpp @ONLY)

# The library, one layer per folder of src/ (docs/architecture.md, "Layers").
# A layer sees its own folder and those of the layers below it, nothing
# above: a kernel file that includes an engine header does not compile.
#   base -> scenario -> kernel -> host -> results -> formats -> engine -> claims -> api
# Every layer sees the public headers (include/mrta), which name no type of
# the kernel, the world, toml++ or Boost.
set(MRTASIM_LAYERS base scenario kernel host results formats engine claims api)
set(MRTASIM_base_SOURCES src/base/errors.cpp src/base/cancellation.cpp src/base/csv.cpp
    src/base/input_file.cpp src/base/file_lock.cpp src/base/atomic_file.cpp)
set(MRTASIM_scenario_SOURCES src/scenario/scenario.cpp src/scenario/scenario_rules.cpp
    src/scenario/scenario_check.cpp src/scenario/workload_keys.cpp src/scenario/mobility_keys.cpp
    src/scenario/gpu_keys.cpp)
set(MRTASIM_kernel_SOURCES src/kernel/kernel.cpp src/kernel/world.cpp src/kernel/metrics.cpp
    src/kernel/faults.cpp src/kernel/trace.cpp src/kernel/workload.cpp src/kernel/mobility.cpp
    src/kernel/world_mobility.cpp src/kernel/gpu.cpp src/kernel/resume.cpp)
set(MRTASIM_host_SOURCES src/host/plugin.cpp src/host/host_services.cpp
    src/host/cycle_driver.cpp src/host/allocator_setup.cpp src/host/diagnostics.cpp
    src/host/isolation.cpp src/host/child_call.cpp src/host/plugin_registry.cpp
    src/host/host_gpu.cpp)
set(MRTASIM_results_SOURCES src/results/stats.cpp src/results/metric_registry.cpp
    src/results/aggregation.cpp)
set(MRTASIM_formats_SOURCES src/formats/replications.cpp src/formats/csv_files.cpp
    src/formats/summary_json.cpp src/formats/console_tables.cpp)
set(MRTASIM_engine_SOURCES src/engine/sweep_spec.cpp src/engine/sweep.cpp
    src/engine/memory_estimate.cpp src/engine/run_pool.cpp src/engine/experiment.cpp
    src/engine/campaign.cpp)
set(MRTASIM_claims_SOURCES src/claims/claim_expression.cpp src/claims/claim_judge.cpp
    src/claims/claims_file.cpp src/claims/claims_study.cpp)
set(MRTASIM_api_SOURCES src/api/version.cpp src/api/writers.cpp)

include(${PROJECT_SOURCE_DIR}/cmake/toml_pin.cmake)
set(below "")
foreach(layer IN LISTS MRTASIM_LAYERS)
  add_library(mrtasim_${layer} OBJECT ${MRTASIM_${layer}_SOURCES})
  target_include_directories(mrtasim_${layer} PUBLIC src/${layer})
  if(below)
    target_link_libraries(mrtasim_${layer} PUBLIC mrtasim_${below})
  else()
    target_include_directories(mrtasim_${layer} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                               ${generated}/include ${generated}/private)
    target_link_libraries(mrtasim_${layer} PUBLIC mrtasim_policy fmt::fmt Boost::headers
                          ${CMAKE_DL_LIBS})
    target_compile_features(mrtasim_${layer} PUBLIC cxx_std_20)
  endif()
  target_compile_options(mrtasim_${layer} PRIVATE ${MRTASIM_WARNINGS})
  mrtasim_pin_compiled_toml(mrtasim_${layer})
  set(below ${layer})
endforeach()

# mrtasim_core: every layer in one static library, for the unit tests and
# the benchmarks, which test the private parts. Nothing installed links it.
add_library(mrtasim_core STATIC)
foreach(layer IN LISTS MRTASIM_LAYERS)
  target_link_libraries(mrtasim_core PUBLIC mrtasim_${layer})
endforeach()

# mrtasim::mrtasim: the shared library of the public API. Built with hidden
# visibility, it exports only what the public headers mark MRTA_API.
add_library(mrtasim SHARED)
add_library(mrtasim::mrtasim ALIAS mrtasim)
foreach(layer IN LISTS MRTASIM_LAYERS)
  target_link_libraries(mrtasim PRIVATE mrtasim_${layer})
endforeach()
target_include_directories(mrtasim PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${generated}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(mrtasim PUBLIC cxx_std_20)
# Every symbol the library uses is defined in it or in what it links: an
# undefined one is a link error here, not a program that fails to start.
target_link_options(mrtasim PRIVATE LINKER:--no-undefined)
set_target_properties(mrtasim PROPERTIES
  OUTPUT_NAME mrtasim VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
  EXPORT_NAME mrtasim)
install(TARGETS mrtasim EXPORT mrtasimTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
# The layers, bottom up, for the test that no layer calls up (tests/).
set(MRTASIM_LAYERS ${MRTASIM_LAYERS} PARENT_SCOPE)
