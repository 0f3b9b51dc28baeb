// Portable uniform draws for the learning library.
//
// The standard distributions (std::uniform_real_distribution, ...) are not
// specified bit for bit and differ between standard libraries, so every draw
// of the library goes through these functions: the same 64-bit stream gives
// the same numbers everywhere. A random source is any callable returning a
// std::uint64_t (std::mt19937_64, or the host's allocator stream).
#ifndef MRTA_NN_RANDOM_HPP
#define MRTA_NN_RANDOM_HPP

#include <concepts>
#include <cstdint>

namespace mrta::nn {

template <class R>
concept RandomSource = requires(R& r) {
  { r() } -> std::convertible_to<std::uint64_t>;
};

// Uniform in [0, 1) from the top 53 bits of one draw.
template <RandomSource R>
double uniform_unit(R& rng) {
  return static_cast<double>(static_cast<std::uint64_t>(rng()) >> 11U) * 0x1.0p-53;
}

// Uniform integer in [0, n), n > 0, without modulo bias (rejection).
// x is refused when x >= limit = M - M % n (M = 2^64 - 1), the largest
// multiple of n not above M. x - x % n is a multiple of n too, so x >= limit
// exactly when x - x % n > M - n: one division per draw instead of two, the
// same numbers.
template <RandomSource R>
std::uint64_t uniform_below(R& rng, std::uint64_t n) {
  const std::uint64_t last = ~std::uint64_t{0} - n;
  for (;;) {
    const auto x = static_cast<std::uint64_t>(rng());
    const std::uint64_t r = x % n;
    if (x - r <= last) {
      return r;
    }
  }
}

}  // namespace mrta::nn

#endif  // MRTA_NN_RANDOM_HPP
