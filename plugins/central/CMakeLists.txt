mrtasim_add_plugin(central central.cpp)
