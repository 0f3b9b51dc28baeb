// Random streams with output that is identical on every platform.
//
// std::mt19937_64 is specified bit for bit by the standard, but the standard
// distributions (uniform_int_distribution, shuffle, ...) are not, so every
// draw goes through the small functions below. Seeds of independent streams
// are derived with SplitMix64 (Steele, Lea & Flood, "Fast splittable
// pseudorandom number generators", OOPSLA 2014).
#ifndef MRTA_RANDOM_HPP
#define MRTA_RANDOM_HPP

#include <algorithm>
#include <cstdint>
#include <random>
#include <string_view>
#include <utility>
#include <vector>

namespace mrta {

// One step of SplitMix64: a good 64-bit mixer for seed derivation.
constexpr std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30U)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27U)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31U);
}

// FNV-1a, to turn a stream's name into part of its seed: the allocator
// stream depends on the allocator's name, never on its position in a list.
constexpr std::uint64_t fnv1a(std::string_view text) {
  std::uint64_t hash = 0xcbf29ce484222325ULL;
  for (const char c : text) {
    hash ^= static_cast<unsigned char>(c);
    hash *= 0x100000001b3ULL;
  }
  return hash;
}

constexpr std::uint64_t derive_seed(std::uint64_t seed, std::string_view stream) {
  return splitmix64(seed ^ splitmix64(fnv1a(stream)));
}

// Weights prepared once for many draws: their running sums, added in the
// order Random::weighted adds them, so that a draw through the table is the
// same index as weighted() gives for the same number, found by binary
// search instead of a scan (a trace draws one area per robot per move).
class WeightTable {
 public:
  explicit WeightTable(const std::vector<double>& weights) : cumulative_(weights.size()) {
    double sum = 0.0;
    for (std::size_t i = 0; i < weights.size(); ++i) {
      sum += weights[i];
      cumulative_[i] = sum;
    }
  }
  [[nodiscard]] double total() const { return cumulative_.empty() ? 0.0 : cumulative_.back(); }
  // The first index whose running sum exceeds `u`; the last when none does.
  [[nodiscard]] std::size_t index_of(double u) const {
    const auto found = std::upper_bound(cumulative_.begin(), cumulative_.end(), u);
    return found == cumulative_.end() ? cumulative_.size() - 1
                                      : static_cast<std::size_t>(found - cumulative_.begin());
  }

 private:
  std::vector<double> cumulative_;
};

class Random {
 public:
  explicit Random(std::uint64_t seed) : engine_(seed) {}

  std::uint64_t next_u64() { return engine_(); }
  // Uniform in [0, 1) with 53 random bits.
  double unit() { return static_cast<double>(engine_() >> 11U) * 0x1.0p-53; }
  // Uniform integer in [0, n), n > 0, without modulo bias (rejection).
  std::uint64_t below(std::uint64_t n) {
    const std::uint64_t limit = ~std::uint64_t{0} - (~std::uint64_t{0} % n);
    std::uint64_t x = engine_();
    while (x >= limit) {
      x = engine_();
    }
    return x % n;
  }
  // Index drawn with the given weights (they need not sum to 1).
  std::size_t weighted(const std::vector<double>& weights) {
    double total = 0.0;
    for (const double w : weights) {
      total += w;
    }
    const double u = unit() * total;
    double cumulative = 0.0;
    for (std::size_t i = 0; i < weights.size(); ++i) {
      cumulative += weights[i];
      if (u < cumulative) {
        return i;
      }
    }
    return weights.size() - 1;
  }
  // weighted(weights) for the table's weights: the same index, the same
  // number drawn.
  std::size_t weighted(const WeightTable& table) { return table.index_of(unit() * table.total()); }
  // Fisher-Yates, drawing from the back (Knuth, TAOCP vol. 2, Algorithm P).
  template <class T>
  void shuffle(std::vector<T>& items) {
    for (std::size_t i = items.size(); i > 1; --i) {
      const auto j = static_cast<std::size_t>(below(i));
      std::swap(items[i - 1], items[j]);
    }
  }

 private:
  std::mt19937_64 engine_;
};

}  // namespace mrta

#endif  // MRTA_RANDOM_HPP
