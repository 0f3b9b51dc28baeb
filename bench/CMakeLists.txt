# Speed targets live here, never in timed tests (docs/performance.md).
add_executable(mrtasim_bench bench_main.cpp bench_dqn.cpp bench_process.cpp bench_mobility.cpp)
target_link_libraries(mrtasim_bench PRIVATE mrtasim_core benchmark::benchmark)
target_compile_definitions(mrtasim_bench PRIVATE MRTASIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  MRTASIM_PLUGIN_BUILD_DIR="${MRTASIM_PLUGIN_BUILD_DIR}")
target_compile_options(mrtasim_bench PRIVATE ${MRTASIM_WARNINGS})
add_dependencies(mrtasim_bench mrta_local mrta_auction mrta_pauction mrta_central)
target_link_libraries(mrtasim_bench PRIVATE mrtasim_nn)
add_dependencies(mrtasim_bench mrta_dqn)
# BM_ProcessStart spawns the built tool.
target_compile_definitions(mrtasim_bench PRIVATE MRTASIM_TOOL="$<TARGET_FILE:mrtasim_tool>")
add_dependencies(mrtasim_bench mrtasim_tool)
