find_package(Threads REQUIRED)
# The figure script, installed (relative to the tool) and in the source tree.
file(RELATIVE_PATH MRTASIM_PLOT_SCRIPT_FROM_BINARY
  ${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR} ${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_DATADIR}/mrtasim/plot/report.py)
# The MPI module, relative to the tool, installed and in the build tree
# (which has the install layout). Not in the plugin folder: it is no
# allocator.
set(MRTASIM_MPI_MODULE_DIR ${CMAKE_INSTALL_LIBDIR}/mrtasim)
file(RELATIVE_PATH MRTASIM_MPI_MODULE_FROM_BINARY
  ${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR} ${CMAKE_INSTALL_PREFIX}/${MRTASIM_MPI_MODULE_DIR}/mrtasim_mpi${CMAKE_SHARED_MODULE_SUFFIX})
configure_file(tool_paths.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/tool_paths.hpp @ONLY)

add_executable(mrtasim_tool main.cpp cli.cpp exit_status.cpp sweep_command.cpp claims_command.cpp
               mpi_job.cpp)
set_target_properties(mrtasim_tool PROPERTIES OUTPUT_NAME mrtasim)
target_include_directories(mrtasim_tool PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_compile_options(mrtasim_tool PRIVATE ${MRTASIM_WARNINGS})
# The library's first client: the public API only (mrtasim::mrtasim), no
# include path into core/src (checked below).
target_link_libraries(mrtasim_tool PRIVATE mrtasim::mrtasim Boost::program_options Threads::Threads
                      fmt::fmt ${CMAKE_DL_LIBS})

# MPI for `mrtasim sweep` under mpirun (docs/cluster.md): on when Open MPI
# and Boost.MPI are found (Debian: libboost-mpi-dev openmpi-bin).
find_package(MPI COMPONENTS CXX QUIET)
find_package(Boost 1.74 QUIET COMPONENTS mpi serialization)
if(MPI_CXX_FOUND AND TARGET Boost::mpi)
  set(MRTASIM_MPI_DEFAULT ON)
else()
  set(MRTASIM_MPI_DEFAULT OFF)
endif()
option(MRTASIM_MPI "Build mrtasim sweep with MPI (Boost.MPI)" ${MRTASIM_MPI_DEFAULT})
if(MRTASIM_MPI)
  if(NOT (MPI_CXX_FOUND AND TARGET Boost::mpi))
    message(FATAL_ERROR "MRTASIM_MPI is ON but MPI or Boost.MPI was not found "
                        "(Debian: libboost-mpi-dev openmpi-bin)")
  endif()
  # Only the module links MPI; the tool loads it (dlopen) when a launcher
  # started it as a rank, so no other command pays for loading Open MPI.
  add_library(mrtasim_mpi MODULE mpi_module.cpp)
  set_target_properties(mrtasim_mpi PROPERTIES
    PREFIX ""
    LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/${MRTASIM_MPI_MODULE_DIR}
    # Open MPI's own folder (from the link path) only: the module needs no
    # library of this project.
    INSTALL_RPATH "")
  target_compile_options(mrtasim_mpi PRIVATE ${MRTASIM_WARNINGS})
  target_link_libraries(mrtasim_mpi PRIVATE Boost::mpi Boost::serialization MPI::MPI_CXX)
  target_compile_definitions(mrtasim_tool PRIVATE MRTASIM_WITH_MPI)
  add_dependencies(mrtasim_tool mrtasim_mpi)
  install(TARGETS mrtasim_mpi LIBRARY DESTINATION ${MRTASIM_MPI_MODULE_DIR})
  find_program(MRTASIM_MPIEXEC NAMES mpirun mpiexec)
endif()
message(STATUS "mrtasim sweep with MPI: ${MRTASIM_MPI}")

install(TARGETS mrtasim_tool RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# The layering rule for the tool (docs/architecture.md, "Layers"): it links
# only the public library, never an internal layer, so a private header
# cannot even be found from tools/.
get_target_property(tool_links mrtasim_tool LINK_LIBRARIES)
foreach(dependency IN LISTS tool_links)
  if(dependency MATCHES "^mrtasim_(core|base|scenario|kernel|host|results|formats|engine|api)$")
    message(FATAL_ERROR "tools/mrtasim links the internal target ${dependency}: the tool may use "
                        "the public API (mrtasim::mrtasim) only")
  endif()
endforeach()
get_target_property(tool_includes mrtasim_tool INCLUDE_DIRECTORIES)
get_target_property(tool_sources mrtasim_tool SOURCES)
foreach(dir IN LISTS tool_includes)
  if(dir MATCHES "/core/src")
    message(FATAL_ERROR "tools/mrtasim has the include path ${dir} into the library's private parts")
  endif()
endforeach()
foreach(source IN LISTS tool_sources)
  file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/${source} private_includes REGEX "#include [<\"].*core/src/")
  if(private_includes)
    message(FATAL_ERROR "tools/mrtasim/${source} includes a private header: ${private_includes}")
  endif()
endforeach()
