// The clock of the decision times (--timing): the processor's time-stamp
// counter where it ticks at a constant rate whatever the processor's state
// (an "invariant" TSC, CPUID 0x80000007 EDX bit 8), read with one
// instruction, else std::chrono::steady_clock in nanoseconds. A robot's
// turn is timed with two reads: steady_clock costs about 25 ns a read
// (the vDSO and its clock source), the counter about 10 ns, and a turn of
// `local` about 160 ns (docs/performance.md, "Decision timing").
//
// Ticks become nanoseconds by the ratio of the two clocks over the run
// (TickCalibration): no calibration loop at start-up, and no frequency to
// trust from the processor's name or the kernel.
#ifndef MRTA_TICK_CLOCK_HPP
#define MRTA_TICK_CLOCK_HPP

#include <chrono>
#include <cstdint>
#include <optional>

#if defined(__x86_64__) || defined(__i386__)
#include <cpuid.h>
#include <x86intrin.h>
#define MRTA_TICK_CLOCK_TSC 1
#endif

namespace mrta {

class TickClock {
 public:
  // Decided once per process: the counter, when it is invariant.
  TickClock() : tsc_(has_invariant_tsc()) {}
  // A clock that reads steady_clock whatever the processor (tests).
  static TickClock steady() {
    TickClock clock;
    clock.tsc_ = false;
    return clock;
  }

  [[nodiscard]] std::uint64_t now() const {
#ifdef MRTA_TICK_CLOCK_TSC
    if (tsc_) {
      return __rdtsc();
    }
#endif
    return steady_ns();
  }
  [[nodiscard]] bool uses_tsc() const {
    return tsc_;
  }

  static std::uint64_t steady_ns() {
    return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                          std::chrono::steady_clock::now().time_since_epoch())
                                          .count());
  }

  static bool has_invariant_tsc() {
#ifdef MRTA_TICK_CLOCK_TSC
    static const bool invariant = [] {
      unsigned eax = 0, ebx = 0, ecx = 0, edx = 0;
      // 0 when the processor has no such leaf.
      return __get_cpuid(0x80000007U, &eax, &ebx, &ecx, &edx) != 0 && (edx & (1U << 8)) != 0;
    }();
    return invariant;
#else
    return false;
#endif
  }

 private:
  bool tsc_;
};

// Both clocks read at the start of a run and again at its end: their ratio
// is the length of a tick in nanoseconds over that run. Each reading is the
// steady clock read between two counter reads, the pair taken again when
// something (an interrupt, a preemption) came between them, so that it
// is off by at most half the bracket, a few tens of nanoseconds. A window
// shorter than kMinWindowNs is waited out to that length (a short run's
// few decisions cannot be timed better than that), and one in which the
// counter did not advance (a thread moved to a processor whose counter
// disagrees) is measured again on the spot.
class TickCalibration {
 public:
  static constexpr std::uint64_t kMinWindowNs = 20'000;

  explicit TickCalibration(const TickClock& clock) : clock_(clock), start_(read(clock)) {}
  // nullopt when no length can be told (no valid reading, or a counter
  // that does not advance): then the run reports no decision times rather
  // than wrong ones.
  [[nodiscard]] std::optional<double> ns_per_tick() const {
    if (!clock_.uses_tsc()) {
      return 1.0;
    }
    double ratio = ratio_since(start_);
    if (ratio <= 0) {
      ratio = ratio_since(read(clock_));  // both readings on this processor
    }
    if (ratio <= 0) {
      return std::nullopt;
    }
    return ratio;
  }

 private:
  struct Reading {
    std::uint64_t ticks = 0;
    std::uint64_t ns = 0;
    bool valid = false;  // the counter did not go back across the bracket
  };
  static Reading read(const TickClock& clock) {
    // Below this many ticks between the counter reads, nothing came
    // between them: a steady-clock read takes about a hundred.
    constexpr std::uint64_t kTightTicks = 2'000;
    Reading best;
    std::uint64_t best_width = ~std::uint64_t{0};
    for (int attempt = 0; attempt < 8 && best_width > kTightTicks; ++attempt) {
      const std::uint64_t before = clock.now();
      const std::uint64_t ns = TickClock::steady_ns();
      const std::uint64_t after = clock.now();
      if (after >= before && after - before < best_width) {
        best_width = after - before;
        best = {before + best_width / 2, ns, true};
      }
    }
    return best;
  }
  // ns per tick from `from` to now, after at least kMinWindowNs; 0 when the
  // counter did not advance.
  [[nodiscard]] double ratio_since(const Reading& from) const {
    if (!from.valid) {
      return 0;
    }
    while (TickClock::steady_ns() - from.ns < kMinWindowNs) {
    }
    const Reading to = read(clock_);
    if (!to.valid || to.ticks <= from.ticks || to.ns <= from.ns) {
      return 0;
    }
    return static_cast<double>(to.ns - from.ns) / static_cast<double>(to.ticks - from.ticks);
  }

  TickClock clock_;
  Reading start_;
};

}  // namespace mrta

#endif  // MRTA_TICK_CLOCK_HPP
