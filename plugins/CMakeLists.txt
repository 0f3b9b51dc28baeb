# mrtasim_plugin(<name> <sources>...): one allocator = one shared library
# mrta_<name>.so that links only the public policy headers.
function(mrtasim_plugin name)
  add_library(mrta_${name} MODULE ${ARGN})
  target_link_libraries(mrta_${name} PRIVATE mrtasim_policy)
  set_target_properties(mrta_${name} PROPERTIES PREFIX "")
  install(TARGETS mrta_${name} LIBRARY DESTINATION ${MRTASIM_PLUGIN_INSTALL_DIR})
endfunction()

add_subdirectory(local)
add_subdirectory(auction)
add_subdirectory(pauction)
add_subdirectory(central)
add_subdirectory(dqn)
