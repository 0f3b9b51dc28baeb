// The state behind mrta::CancellationToken (mrta/engine.hpp): one atomic in
// memory shared with the child processes forked after it (isolation.cpp),
// so that a run in a child sees a cancel() of the parent between cycles.
#ifndef MRTA_CANCELLATION_HPP
#define MRTA_CANCELLATION_HPP

#include <mrta/engine.hpp>

#include <atomic>
#include <cstdint>

namespace mrta {

struct CancellationToken::State {
  enum Level : std::int32_t { kRunning = 0, kStopStarting = 1, kCancel = 2 };
  // Lock-free, so a store is async-signal-safe and works across processes.
  std::atomic<std::int32_t> level{kRunning};
  // Unique per token in this process: a child process forked while another
  // token lived at the same address must not take this one for it
  // (isolation.cpp starts a new child for a new token).
  std::uint64_t id = 0;

  [[nodiscard]] bool stopping() const noexcept {
    return level.load(std::memory_order_relaxed) >= kStopStarting;
  }
  [[nodiscard]] bool cancelled() const noexcept {
    return level.load(std::memory_order_relaxed) >= kCancel;
  }
};
static_assert(std::atomic<std::int32_t>::is_always_lock_free);

}  // namespace mrta

#endif  // MRTA_CANCELLATION_HPP
