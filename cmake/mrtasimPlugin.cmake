# mrtasim_add_plugin(<name> <sources>...): builds the allocator plugin
# mrta_<name>.so against the policy headers only (mrtasim::policy), with
# hidden visibility, so only the entry point is exported. The one plugin
# function: the in-tree plugins and the installed package
# (find_package(mrtasim)) both use it.
#
# Without a build type (CMAKE_BUILD_TYPE empty, single-config generator) the
# plugin is still built with the compiler's Release flags: an unoptimised
# plugin makes every run several times slower, and the empty default is easy
# to miss. A build type given by the user, or a multi-config generator, is
# kept.
function(mrtasim_add_plugin name)
  add_library(mrta_${name} MODULE ${ARGN})
  target_link_libraries(mrta_${name} PRIVATE mrtasim::policy)
  set_target_properties(mrta_${name} PROPERTIES PREFIX "" CXX_VISIBILITY_PRESET hidden
                        VISIBILITY_INLINES_HIDDEN ON CXX_STANDARD 20 CXX_STANDARD_REQUIRED ON)
  get_property(multi_config GLOBAL PROPERTY GENERATOR_IS_MULTI_CONFIG)
  if(NOT CMAKE_BUILD_TYPE AND NOT multi_config)
    foreach(lang IN ITEMS C CXX)
      if(DEFINED CMAKE_${lang}_FLAGS_RELEASE)
        separate_arguments(flags NATIVE_COMMAND "${CMAKE_${lang}_FLAGS_RELEASE}")
        target_compile_options(mrta_${name} PRIVATE "$<$<COMPILE_LANGUAGE:${lang}>:${flags}>")
      endif()
    endforeach()
    message(STATUS "mrtasim_add_plugin(${name}): no CMAKE_BUILD_TYPE given, building it optimised "
                   "(${CMAKE_CXX_FLAGS_RELEASE})")
  endif()
endfunction()
