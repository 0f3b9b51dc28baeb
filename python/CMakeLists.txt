# The Python package mrtasim (docs/python.md): the extension mrtasim._core
# over the public API (mrtasim::mrtasim), and the pure-Python modules beside
# it. In the build tree it is importable from build/<preset>/python:
#   PYTHONPATH=build/release/python python3 -c "import mrtasim"
set(package_dir ${PROJECT_BINARY_DIR}/python/mrtasim)
pybind11_add_module(mrtasim_python MODULE src/module.cpp src/python_allocator.cpp
                    src/environment.cpp src/claims.cpp)
set_target_properties(mrtasim_python PROPERTIES OUTPUT_NAME _core
                      LIBRARY_OUTPUT_DIRECTORY ${package_dir})
target_link_libraries(mrtasim_python PRIVATE mrtasim::mrtasim Boost::context)
# The environment computes the dqn plugin's features, masks and rewards with
# the plugin's own header-only code (model 6.5), not a copy of it.
target_include_directories(mrtasim_python PRIVATE ${PROJECT_SOURCE_DIR}/plugins/dqn)
target_compile_options(mrtasim_python PRIVATE ${MRTASIM_WARNINGS})

# The pure-Python modules, copied beside the extension at build time.
file(GLOB MRTASIM_PYTHON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/mrtasim/*.py
     ${CMAKE_CURRENT_SOURCE_DIR}/mrtasim/*.pyi ${CMAKE_CURRENT_SOURCE_DIR}/mrtasim/py.typed)
set(copied "")
foreach(source IN LISTS MRTASIM_PYTHON_SOURCES)
  get_filename_component(name ${source} NAME)
  add_custom_command(OUTPUT ${package_dir}/${name}
                     COMMAND ${CMAKE_COMMAND} -E copy_if_different ${source} ${package_dir}/${name}
                     DEPENDS ${source})
  list(APPEND copied ${package_dir}/${name})
endforeach()
add_custom_target(mrtasim_python_sources ALL DEPENDS ${copied})
add_dependencies(mrtasim_python mrtasim_python_sources)

# Installed into Python's library folder under the prefix
# (lib/python3.X/dist-packages, on Debian's sys.path for /usr/local); the
# extension finds libmrtasim relative to itself.
if(NOT DEFINED MRTASIM_PYTHON_INSTALL_DIR)
  set(MRTASIM_PYTHON_INSTALL_DIR
      lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages CACHE STRING
      "Where `cmake --install` puts the mrtasim Python package (relative to the prefix)")
endif()
if(IS_ABSOLUTE "${MRTASIM_PYTHON_INSTALL_DIR}")
  message(FATAL_ERROR "MRTASIM_PYTHON_INSTALL_DIR must be relative to the install prefix: "
                      "${MRTASIM_PYTHON_INSTALL_DIR}")
endif()
file(RELATIVE_PATH libdir_from_package ${CMAKE_INSTALL_PREFIX}/${MRTASIM_PYTHON_INSTALL_DIR}/mrtasim
     ${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_LIBDIR})
file(RELATIVE_PATH libdir_from_build_package ${package_dir} ${PROJECT_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR})
# One RUNPATH, relative to the extension: the build tree's, padded with "./"
# so that the install step can write the installed one over it in place
# (an ELF string may shrink, never grow), and no empty entry is left for
# the loader to read as the working directory.
string(REPEAT "./" 24 padding)
set(build_rpath "$ORIGIN/${padding}${libdir_from_build_package}")
set_target_properties(mrtasim_python PROPERTIES INSTALL_RPATH "${build_rpath}")
install(TARGETS mrtasim_python LIBRARY DESTINATION ${MRTASIM_PYTHON_INSTALL_DIR}/mrtasim)
install(CODE "
  file(RPATH_CHANGE
       FILE \"\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/${MRTASIM_PYTHON_INSTALL_DIR}/mrtasim/$<TARGET_FILE_NAME:mrtasim_python>\"
       OLD_RPATH \"${build_rpath}\" NEW_RPATH \"$ORIGIN/${libdir_from_package}\")")
install(FILES ${MRTASIM_PYTHON_SOURCES} DESTINATION ${MRTASIM_PYTHON_INSTALL_DIR}/mrtasim)
