mrtasim_plugin(auction auction.cpp)
