// The discrete-event kernel: a queue of callbacks ordered by
// (time, phase, sequence). It knows nothing of robots or tasks.
//
// The sequence counter makes events scheduled for the same time and phase run
// in the order they were scheduled (SimPy's event id, OMNeT++'s insertOrder),
// so a run is deterministic. Cancellation uses tombstones: a cancelled event
// stays queued and is skipped when it comes up.
//
// A calendar queue: one bucket per time over a window of times from now(),
// each bucket its events in (phase, sequence) order, so scheduling and
// running an event cost O(1) where a heap cost O(log n) and mispredicted
// branches. Events beyond the window (a time further ahead than the window
// may grow to) wait in a heap and move into their bucket when the window
// reaches them, before any later-scheduled event of that time can. The
// order is exactly the (time, phase, sequence) order of a heap.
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
  // A typed event: a plain function, its object and one argument (a task
  // id, a cycle). The run's own events are all of this kind, so they cost
  // no std::function (no allocation, no type-erased copy and destroy).
  using Callback = void (*)(void* context, std::uint64_t argument);

  EventQueue();

  // Schedules callback(context, argument) at (time, phase). REQUIRES:
  // time >= now(), and not earlier in the same time than the phase being
  // run.
  // (Inline: the world schedules every task's completion.)
  EventId schedule(Time time, int phase, Callback callback, void* context,
                   std::uint64_t argument = 0) {
    if (time < now_ || (time == now_ && phase < phase_)) [[unlikely]] {
      scheduled_in_the_past();
    }
    const std::uint32_t slot = take_slot();
    Slot& entry = slots_[slot];
    entry.callback = callback;
    entry.context = context;
    entry.argument = argument;
    entry.live = true;
    ++live_;
    if (static_cast<std::uint64_t>(time - now_) <= mask_) [[likely]] {
      place(time, phase, slot);
    } else {
      place_ahead(time, phase, slot);
    }
    ++next_sequence_;
    return (static_cast<EventId>(entry.generation) << 32U) | slot;
  }
  // The same for any callable.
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
  struct Slot {
    Callback callback = nullptr;
    void* context = nullptr;
    std::uint64_t argument = 0;  // while free: the next free slot
    std::uint32_t generation = 1;
    bool live = false;
  };
  // An event in its time's bucket: the bucket gives the time, the place
  // in it the sequence among events of one phase.
  struct Entry {
    int phase;
    std::uint32_t slot;
  };
  struct Bucket {
    Time time = 0;
    std::size_t head = 0;  // entries before it have run (or were skipped)
    std::vector<Entry> entries;
  };
  // An event beyond the window, in a heap by its full key.
  struct Far {
    EventKey key;
    std::uint32_t slot;
  };
  struct Later {
    bool operator()(const Far& a, const Far& b) const { return b.key < a.key; }
  };

  // The window never grows past this many times: a later event waits in
  // far_ (scenarios allow tasks of 2^20 cycles).
  static constexpr std::size_t kMaxWindow = 1024;

  static constexpr std::uint32_t kNoSlot = 0xffffffffU;

  static void call_handler(void* queue, std::uint64_t slot);
  [[noreturn, gnu::cold]] static void scheduled_in_the_past();
  std::uint32_t take_slot() {
    if (free_slot_ == kNoSlot) [[unlikely]] {
      return new_slot();
    }
    const std::uint32_t slot = free_slot_;
    free_slot_ = static_cast<std::uint32_t>(slots_[slot].argument);
    return slot;
  }
  std::uint32_t new_slot();
  void release(std::uint32_t slot);
  // Into its time's bucket, after every entry of a phase <= its own.
  void place(Time time, int phase, std::uint32_t slot) {
    Bucket& bucket = buckets_[static_cast<std::size_t>(time) & mask_];
    std::vector<Entry>& entries = bucket.entries;
    if (entries.empty()) {
      bucket.time = time;  // (an empty bucket's head is 0)
      entries.push_back(Entry{phase, slot});
    } else if (entries.back().phase <= phase) {
      entries.push_back(Entry{phase, slot});
    } else {
      insert_before_later_phases(bucket, Entry{phase, slot});
    }
    ++in_buckets_;
  }
  void insert_before_later_phases(Bucket& bucket, Entry entry);
  // An event the window does not reach yet: the window grows, or it waits
  // in far_.
  void place_ahead(Time time, int phase, std::uint32_t slot);
  // Doubles the window until it holds `time`, up to kMaxWindow.
  void grow_window(Time time);
  // Moves the events of far_ that the window now holds into their buckets.
  void take_far();
  // Drops the tombstones at the front of far_; false when it is empty.
  bool live_far();
  // Runs the next live event if its time is before `end` (dropping the
  // tombstones before it); false, with the clock unchanged, otherwise.
  bool run_next(Time end);

  std::vector<Bucket> buckets_;  // buckets_[time & mask_], times [now_, now_ + size)
  std::size_t mask_ = 0;
  std::size_t in_buckets_ = 0;  // entries in buckets_, tombstones included
  std::vector<Far> far_;
  // Callbacks live in reusable slots so memory stays bounded by the number
  // of pending events; a generation count makes stale ids harmless.
  std::vector<Slot> slots_;
  std::uint32_t free_slot_ = kNoSlot;  // a list through Slot::argument
  // The callables of schedule(..., Handler), by slot (call_handler).
  std::vector<Handler> handlers_;
  std::uint64_t next_sequence_ = 0;
  std::size_t live_ = 0;
  Time now_ = 0;
  int phase_ = -1;
};

}  // namespace mrta

#endif  // MRTA_KERNEL_HPP
