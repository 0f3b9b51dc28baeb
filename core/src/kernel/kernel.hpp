// The discrete-event kernel: a queue of callbacks ordered by
// (time, phase, sequence). It knows nothing of robots or tasks.
//
// The sequence counter makes events scheduled for the same time and phase run
// in the order they were scheduled (SimPy's event id, OMNeT++'s insertOrder),
// so a run is deterministic. Cancellation uses tombstones: a cancelled event
// stays in the heap and is skipped when it reaches the top.
#ifndef MRTA_KERNEL_HPP
#define MRTA_KERNEL_HPP

#include <cstdint>
#include <functional>
#include <vector>

namespace mrta {

using Time = std::int64_t;

struct EventKey {
  Time time;
  int phase;
  std::uint64_t sequence;

  friend bool operator<(const EventKey& a, const EventKey& b) {
    if (a.time != b.time) {
      return a.time < b.time;
    }
    if (a.phase != b.phase) {
      return a.phase < b.phase;
    }
    return a.sequence < b.sequence;
  }
};

// Identifies a scheduled event for cancellation: slot index in the low 32
// bits, the slot's generation in the high 32. 0 is never a valid id.
using EventId = std::uint64_t;

class EventQueue {
 public:
  using Handler = std::function<void()>;

  // Schedules handler at (time, phase). REQUIRES: time >= now(), and not
  // earlier in the same time than the phase being run.
  EventId schedule(Time time, int phase, Handler handler);
  // Cancels a pending event. Returns false if it already ran or was cancelled.
  bool cancel(EventId id);

  // Runs the next live event; false when the queue is empty.
  bool step();
  // Runs every event with time < end.
  void run_until(Time end);

  [[nodiscard]] Time now() const { return now_; }
  [[nodiscard]] int phase() const { return phase_; }
  [[nodiscard]] bool empty() const { return live_ == 0; }
  [[nodiscard]] std::size_t pending() const { return live_; }

 private:
  struct Entry {
    EventKey key;
    std::uint32_t slot;
  };
  struct Later {
    bool operator()(const Entry& a, const Entry& b) const { return b.key < a.key; }
  };
  struct Slot {
    Handler handler;
    std::uint32_t generation = 1;
    bool live = false;
  };

  void release(std::uint32_t slot);

  std::vector<Entry> heap_;
  // Handlers live in reusable slots so memory stays bounded by the number of
  // pending events; a generation count makes stale ids harmless.
  std::vector<Slot> slots_;
  std::vector<std::uint32_t> free_slots_;
  std::uint64_t next_sequence_ = 0;
  std::size_t live_ = 0;
  Time now_ = 0;
  int phase_ = -1;
};

}  // namespace mrta

#endif  // MRTA_KERNEL_HPP
