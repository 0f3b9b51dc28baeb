# The learning library (header-only: nn/*.hpp): a small Eigen MLP, Adam,
# losses, experience replay, a DQN agent and the model file. Other learning
# plugins, the tests and the benchmarks link it.
add_library(mrtasim_nn INTERFACE)
target_include_directories(mrtasim_nn INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mrtasim_nn INTERFACE Eigen3::Eigen mrtasim_policy)
# Exact square roots: identical results on every CPU (nn/eigen.hpp).
target_compile_definitions(mrtasim_nn INTERFACE EIGEN_FAST_MATH=0)
# No fused multiply-add: the AVX-512 kernels (nn/kernels.hpp) run where FMA
# exists, and a multiply-add fused there would round differently from the
# SSE2 and AVX code. (No -march: plain x86-64 has no FMA to fuse into.)
target_compile_options(mrtasim_nn INTERFACE $<$<CXX_COMPILER_ID:GNU,Clang>:-ffp-contract=off>)
target_compile_features(mrtasim_nn INTERFACE cxx_std_20)

# The `dqn` allocator (model 6.5).
mrtasim_add_plugin(dqn dqn.cpp)
target_link_libraries(mrta_dqn PRIVATE mrtasim_nn)
