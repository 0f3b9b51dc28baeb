find_package(Threads REQUIRED)
add_executable(mrtasim main.cpp)
target_link_libraries(mrtasim PRIVATE mrtasim_core Boost::program_options Threads::Threads)
install(TARGETS mrtasim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
