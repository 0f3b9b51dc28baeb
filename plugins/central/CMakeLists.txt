mrtasim_plugin(central central.cpp)
