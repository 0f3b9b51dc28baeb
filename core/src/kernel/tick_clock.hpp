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
// is the length of a tick in nanoseconds over that run.
class TickCalibration {
 public:
  explicit TickCalibration(const TickClock& clock)
      : clock_(clock), ticks_(clock.now()), ns_(TickClock::steady_ns()) {}
  [[nodiscard]] double ns_per_tick() const {
    if (!clock_.uses_tsc()) {
      return 1.0;
    }
    const std::uint64_t ticks_now = clock_.now();
    const std::uint64_t ns = TickClock::steady_ns() - ns_;
    // No tick counted (or a counter that went back, see timed_call): the
    // ticks are taken as nanoseconds.
    return ticks_now <= ticks_ ? 1.0
                               : static_cast<double>(ns) / static_cast<double>(ticks_now - ticks_);
  }

 private:
  TickClock clock_;
  std::uint64_t ticks_;
  std::uint64_t ns_;
};

}  // namespace mrta

#endif  // MRTA_TICK_CLOCK_HPP
