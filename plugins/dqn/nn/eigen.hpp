// Eigen, configured for results that are identical on every machine.
//
// With EIGEN_FAST_MATH (Eigen's default), a float square root on SSE is an
// approximate reciprocal square root plus one Newton step; the approximation
// (rsqrtps) differs between processor vendors, so Adam's updates would too.
// EIGEN_FAST_MATH=0 makes it the exact, correctly rounded sqrtps. The CMake
// target mrtasim_nn defines it for everything that links the library; the
// check below catches a translation unit that included Eigen before us
// without it.
#ifndef MRTA_NN_EIGEN_HPP
#define MRTA_NN_EIGEN_HPP

#ifndef EIGEN_FAST_MATH
#define EIGEN_FAST_MATH 0
#endif
#if EIGEN_FAST_MATH
#error "the mrtasim learning library needs EIGEN_FAST_MATH=0 (include nn headers before Eigen)"
#endif

#include <Eigen/Core>

#endif  // MRTA_NN_EIGEN_HPP
