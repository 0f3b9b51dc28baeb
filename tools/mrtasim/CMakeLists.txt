find_package(Threads REQUIRED)
add_executable(mrtasim main.cpp cli.cpp sweep_command.cpp mpi_job.cpp)
target_link_libraries(mrtasim PRIVATE mrtasim_core Boost::program_options Threads::Threads)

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
  target_compile_definitions(mrtasim PRIVATE MRTASIM_WITH_MPI)
  target_link_libraries(mrtasim PRIVATE Boost::mpi Boost::serialization MPI::MPI_CXX)
  find_program(MRTASIM_MPIEXEC NAMES mpirun mpiexec)
endif()
message(STATUS "mrtasim sweep with MPI: ${MRTASIM_MPI}")

install(TARGETS mrtasim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
