add_subdirectory(mrtasim)
