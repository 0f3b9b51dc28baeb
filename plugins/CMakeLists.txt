# The published allocators, one plugin each (mrtasim_add_plugin, the same
# function the installed package gives third parties).
include(${PROJECT_SOURCE_DIR}/cmake/mrtasimPlugin.cmake)

# Code the market-based plugins share: the bid function of model 6.2.
add_library(mrtasim_plugin_common INTERFACE)
target_include_directories(mrtasim_plugin_common INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/common)
target_link_libraries(mrtasim_plugin_common INTERFACE mrtasim_policy)

set(MRTASIM_PLUGINS local auction pauction central dqn)
foreach(plugin IN LISTS MRTASIM_PLUGINS)
  add_subdirectory(${plugin})
  # In the build tree where the library looks for them, as once installed.
  set_target_properties(mrta_${plugin} PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${MRTASIM_PLUGIN_BUILD_DIR})
  target_compile_options(mrta_${plugin} PRIVATE ${MRTASIM_WARNINGS})
  install(TARGETS mrta_${plugin} LIBRARY DESTINATION ${MRTASIM_PLUGIN_INSTALL_DIR})
endforeach()
