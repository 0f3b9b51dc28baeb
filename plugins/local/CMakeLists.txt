mrtasim_plugin(local local.cpp)
