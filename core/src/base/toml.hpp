// toml++ for mrtasim: include it only through this header.
//
// mrtasim uses the compiled toml++ library (libtomlplusplus), never its
// header-only form: in toml++ 3.3 the header-only parser executes undefined
// behaviour on a 15-byte document and trips an internal assertion (an
// abort) on `[ = 1`, both of which the compiled library refuses as parse
// errors (tests/fuzz/corpus/scenario/toml-*). The pin is checked here, at
// compile time, and in core/CMakeLists.txt.
#ifndef MRTA_TOML_HPP
#define MRTA_TOML_HPP

#define TOML_EXCEPTIONS 1
#include <toml++/toml.h>

#if !defined(TOML_HEADER_ONLY) || TOML_HEADER_ONLY
#error "mrtasim must link the compiled toml++ library (TOML_HEADER_ONLY=0, libtomlplusplus)"
#endif

#endif  // MRTA_TOML_HPP
