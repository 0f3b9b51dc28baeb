mrtasim_plugin(pauction pauction.cpp)
