# toml++ in its compiled form only (core/src/base/toml.hpp says why). Included
# by the main build and by tests/fuzz after find_package(tomlplusplus).
#
# mrtasim_pin_compiled_toml(TARGET): refuses a header-only tomlplusplus
# target (an INTERFACE library, nothing to link) and makes every
# translation unit of TARGET and of its users see TOML_HEADER_ONLY=0.
function(mrtasim_pin_compiled_toml target)
  get_target_property(type tomlplusplus::tomlplusplus TYPE)
  if(type STREQUAL "INTERFACE_LIBRARY")
    message(FATAL_ERROR
      "tomlplusplus::tomlplusplus is header-only; mrtasim needs the compiled toml++ library "
      "(Debian: libtomlplusplus-dev), whose parser refuses inputs that the header-only "
      "parser of toml++ 3.3 mishandles (see core/src/base/toml.hpp)")
  endif()
  target_compile_definitions(${target} PUBLIC TOML_HEADER_ONLY=0)
  target_link_libraries(${target} PUBLIC tomlplusplus::tomlplusplus)
endfunction()
