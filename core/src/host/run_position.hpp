// Where a run is: the cycle and the plugin call in progress. The simulation
// keeps it up to date (a few stores per call) when RunOptions.position is
// set; a run in a child process (isolation.hpp) keeps it in memory shared
// with the parent, which reads it when the child dies, to say where.
#ifndef MRTA_RUN_POSITION_HPP
#define MRTA_RUN_POSITION_HPP

#include <atomic>
#include <cstdint>

namespace mrta {

struct RunPosition {
  enum class Phase : std::int32_t {
    Host,  // between plugin calls
    Create,
    LoadState,
    CoordinatorTurn,
    RobotTurn,
    Answer,
    OnEvent,
    EndCycle,
    SaveState,
    Destroy,
  };

  // Lock-free atomics work across processes in shared memory; relaxed
  // stores are enough, since the reader looks only once the writer is dead.
  std::atomic<std::int64_t> cycle{0};
  std::atomic<Phase> phase{Phase::Host};
  std::atomic<std::int32_t> robot{-1};
  std::atomic<std::int32_t> area{-1};
  std::atomic<std::int32_t> offerer{-1};  // for an answer: the offering robot
  // Set in the child when a plugin calls exit() (isolation.cpp).
  std::atomic<std::int32_t> exit_called{0};
  std::atomic<std::int32_t> exit_status{0};

  struct Snapshot {
    std::int64_t cycle;
    Phase phase;
    std::int32_t robot, area, offerer;
  };
  [[nodiscard]] Snapshot load() const {
    return {cycle.load(std::memory_order_relaxed), phase.load(std::memory_order_relaxed),
            robot.load(std::memory_order_relaxed), area.load(std::memory_order_relaxed),
            offerer.load(std::memory_order_relaxed)};
  }
  void store(const Snapshot& s) {
    cycle.store(s.cycle, std::memory_order_relaxed);
    phase.store(s.phase, std::memory_order_relaxed);
    robot.store(s.robot, std::memory_order_relaxed);
    area.store(s.area, std::memory_order_relaxed);
    offerer.store(s.offerer, std::memory_order_relaxed);
  }
};
static_assert(std::atomic<std::int64_t>::is_always_lock_free &&
              std::atomic<std::int32_t>::is_always_lock_free &&
              std::atomic<RunPosition::Phase>::is_always_lock_free);

// Marks a plugin call for its duration. Calls nest (an answer or an event
// inside a robot's turn), so the previous position comes back afterwards.
class PositionScope {
 public:
  PositionScope(RunPosition* position, RunPosition::Phase phase, std::int64_t cycle,
                std::int32_t robot = -1, std::int32_t area = -1, std::int32_t offerer = -1)
      : position_(position) {
    if (position_ != nullptr) {
      previous_ = position_->load();
      position_->store({cycle, phase, robot, area, offerer});
    }
  }
  ~PositionScope() {
    if (position_ != nullptr) {
      position_->store(previous_);
    }
  }
  PositionScope(const PositionScope&) = delete;
  PositionScope& operator=(const PositionScope&) = delete;

 private:
  RunPosition* position_;
  RunPosition::Snapshot previous_{};
};

}  // namespace mrta

#endif  // MRTA_RUN_POSITION_HPP
