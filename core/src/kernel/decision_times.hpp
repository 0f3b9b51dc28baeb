// Wall-clock times of an allocator's decision calls (--timing), in memory
// that does not grow with the run: a log-linear histogram (the layout of
// HdrHistogram, G. Tene) of clock ticks (tick_clock.hpp: nanoseconds, or
// the processor's time-stamp counter, converted with ns_per_tick). Times
// below 128 ticks are exact; above, a bucket spans 1/128 of its power of
// two, and a quantile is its bucket's midpoint: within 0.4 % of the exact
// order statistic. The mean is exact in ticks. Keeping every time instead cost 8
// bytes per decision (64 MB for 10,000 robots x 800 cycles) and a third of
// such a run's time.
#ifndef MRTA_DECISION_TIMES_HPP
#define MRTA_DECISION_TIMES_HPP

#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace mrta {

class DecisionTimes {
 public:
  void add(std::uint64_t ticks) {
    if (counts_.empty()) {
      counts_.assign(kBuckets, 0);  // only a timed run pays for the table
    }
    ++counts_[index_of(ticks)];
    total_ticks_ += ticks;
    ++count_;
  }
  // The length of a tick (TickCalibration); 1 when the ticks are ns.
  void set_ns_per_tick(double ns) { ns_per_tick_ = ns; }
  [[nodiscard]] std::uint64_t count() const { return count_; }
  [[nodiscard]] double mean_us() const {
    return count_ == 0 ? 0.0
                       : static_cast<double>(total_ticks_) * ns_per_tick_ /
                             static_cast<double>(count_) / 1e3;
  }
  // Nearest-rank quantile q in (0, 1], in microseconds; 0 when empty.
  [[nodiscard]] double quantile_us(double q) const {
    if (count_ == 0) {
      return 0.0;
    }
    const auto rank = static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(count_)));
    std::uint64_t seen = 0;
    for (std::size_t i = 0; i < counts_.size(); ++i) {
      seen += counts_[i];
      if (seen >= rank) {
        return midpoint_ns(i) * ns_per_tick_ / 1e3;
      }
    }
    return midpoint_ns(counts_.size() - 1) * ns_per_tick_ / 1e3;
  }

  // Bucket layout (public for the unit test).
  static constexpr int kSubBits = 7;
  static constexpr std::size_t kBuckets = static_cast<std::size_t>(64 - kSubBits + 1) << kSubBits;
  static std::size_t index_of(std::uint64_t ns) {
    if (ns < (std::uint64_t{1} << kSubBits)) {
      return static_cast<std::size_t>(ns);
    }
    const int shift = static_cast<int>(std::bit_width(ns)) - 1 - kSubBits;
    const std::uint64_t sub = (ns >> shift) - (std::uint64_t{1} << kSubBits);
    return (static_cast<std::size_t>(shift + 1) << kSubBits) + static_cast<std::size_t>(sub);
  }
  static double midpoint_ns(std::size_t index) {
    const std::size_t group = index >> kSubBits;
    const std::uint64_t sub = index & ((std::size_t{1} << kSubBits) - 1);
    if (group == 0) {
      return static_cast<double>(sub);
    }
    const int shift = static_cast<int>(group) - 1;
    const double low = std::ldexp(static_cast<double>((std::uint64_t{1} << kSubBits) + sub), shift);
    const double width = std::ldexp(1.0, shift);
    return low + (width - 1.0) / 2.0;
  }

 private:
  std::vector<std::uint64_t> counts_;
  std::uint64_t total_ticks_ = 0;
  std::uint64_t count_ = 0;
  double ns_per_tick_ = 1.0;
};

}  // namespace mrta

#endif  // MRTA_DECISION_TIMES_HPP
