#include "faults.hpp"

#include <cmath>
#include <string>

#include "random.hpp"

namespace mrta {

double FaultClock::Stream::unit() {
  state += 0x9e3779b97f4a7c15ULL;
  std::uint64_t z = state;
  z = (z ^ (z >> 30U)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27U)) * 0x94d049bb133111ebULL;
  z ^= z >> 31U;
  return static_cast<double>(z >> 11U) * 0x1.0p-53;
}

Time FaultClock::cycles_of(double drawn) {
  const double up = std::ceil(drawn);
  // Above 2^62 cycles is beyond any run (cycles <= 2^40): clamp before the
  // conversion, which would be undefined.
  if (!(up < 0x1.0p62)) {
    return Time{1} << 62;
  }
  return up < 1 ? 1 : static_cast<Time>(up);
}

FaultClock::FaultClock(const FaultSpec& spec, std::uint64_t seed) : spec_(spec) {
  const std::uint64_t base = derive_seed(seed, "faults");
  streams_.resize(spec.mtbf.size());
  for (std::size_t r = 0; r < spec.mtbf.size(); ++r) {
    streams_[r].state = derive_seed(base, "robot:" + std::to_string(r));
    if (spec.mtbf[r] > 0) {
      // Every robot is up at cycle 0 and fails first after an up time.
      next_.push({draw(static_cast<int>(r), true), static_cast<int>(r), true});
    }
  }
}

Time FaultClock::draw(int robot, bool up_time) {
  const auto r = static_cast<std::size_t>(robot);
  const double mean = up_time ? spec_.mtbf[r] : spec_.mttr[r];
  const FaultSpec::Times kind = up_time ? spec_.time_to_failure : spec_.time_to_repair;
  // A stream is drawn from only for the exponential times, so a robot's
  // fixed times leave its stream as it was.
  if (kind == FaultSpec::Times::Fixed) {
    return cycles_of(mean);
  }
  // Inversion: -mean * ln(1 - u) is exponential with that mean.
  return cycles_of(-mean * std::log1p(-streams_[r].unit()));
}

FaultClock::Transition FaultClock::take(Time t) {
  const Transition now = next_.top();
  next_.pop();
  // The robot's next transition: a failure is followed by its repair, a
  // repair by its next failure. Drawn from `t`: none is ever in the past.
  const Time after = draw(now.robot, !now.fails);
  next_.push({t + after, now.robot, !now.fails});
  return now;
}

}  // namespace mrta
