// When robots fail and are repaired (docs/model.md "Robot failures"): each
// robot's up and down times are drawn from a stream of its own, so they are
// the same for every allocator of a run (the environment, model section 7)
// and do not depend on the other robots or on anything an allocator does.
#ifndef MRTA_FAULTS_HPP
#define MRTA_FAULTS_HPP

#include <cstdint>
#include <queue>
#include <vector>

#include "kernel.hpp"
#include "scenario.hpp"

namespace mrta {

class FaultClock {
 public:
  // `seed` is the run's (replication's) seed; the streams derive from it.
  FaultClock(const FaultSpec& spec, std::uint64_t seed);

  struct Transition {
    Time time = 0;
    int robot = 0;
    bool fails = true;  // false: the repair
  };
  // Whether a transition is due at `t` (none is earlier: they are taken in
  // order, every cycle).
  [[nodiscard]] bool due(Time t) const { return !next_.empty() && next_.top().time <= t; }
  // The next transition due at `t`, in robot id order among those of the
  // same cycle, and the robot's following one drawn. REQUIRES: due(t).
  Transition take(Time t);

  // The cycles a robot stays up or down from a transition: ceil of the
  // drawn time, at least 1 (exported for the unit tests).
  static Time cycles_of(double drawn);

 private:
  // SplitMix64 as a generator (Steele, Lea & Flood 2014): 8 bytes a robot,
  // so a fleet of 100,000 robots keeps 0.8 MB of stream state.
  struct Stream {
    std::uint64_t state = 0;
    double unit();  // uniform in [0, 1), 53 bits
  };
  Time draw(int robot, bool up_time);

  struct Later {
    bool operator()(const Transition& a, const Transition& b) const {
      return a.time != b.time ? a.time > b.time : a.robot > b.robot;
    }
  };
  const FaultSpec& spec_;
  std::vector<Stream> streams_;
  std::priority_queue<Transition, std::vector<Transition>, Later> next_;
};

}  // namespace mrta

#endif  // MRTA_FAULTS_HPP
