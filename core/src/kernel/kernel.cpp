#include "kernel.hpp"

#include <algorithm>
#include <cassert>
#include <stdexcept>
#include <utility>

namespace mrta {

EventId EventQueue::schedule(Time time, int phase, Handler handler) {
  if (time < now_ || (time == now_ && phase < phase_)) {
    throw std::logic_error("event scheduled in the past");
  }
  std::uint32_t slot = 0;
  if (free_slots_.empty()) {
    slot = static_cast<std::uint32_t>(slots_.size());
    slots_.emplace_back();
  } else {
    slot = free_slots_.back();
    free_slots_.pop_back();
  }
  Slot& entry = slots_[slot];
  entry.handler = std::move(handler);
  entry.live = true;
  heap_.push_back(Entry{EventKey{time, phase, next_sequence_++}, slot});
  std::push_heap(heap_.begin(), heap_.end(), Later{});
  ++live_;
  return (static_cast<EventId>(entry.generation) << 32U) | slot;
}

bool EventQueue::cancel(EventId id) {
  const auto slot = static_cast<std::uint32_t>(id & 0xffffffffU);
  const auto generation = static_cast<std::uint32_t>(id >> 32U);
  if (slot >= slots_.size() || slots_[slot].generation != generation || !slots_[slot].live) {
    return false;
  }
  // Tombstone: the heap entry stays and is skipped when popped.
  slots_[slot].live = false;
  slots_[slot].handler = nullptr;
  --live_;
  return true;
}

void EventQueue::release(std::uint32_t slot) {
  Slot& entry = slots_[slot];
  entry.handler = nullptr;
  entry.live = false;
  ++entry.generation;
  if (entry.generation == 0) {
    entry.generation = 1;  // keep 0 free so that id 0 never names an event
  }
  free_slots_.push_back(slot);
}

bool EventQueue::step() {
  while (!heap_.empty()) {
    std::pop_heap(heap_.begin(), heap_.end(), Later{});
    const Entry top = heap_.back();
    heap_.pop_back();
    Slot& entry = slots_[top.slot];
    if (!entry.live) {
      release(top.slot);
      continue;
    }
    now_ = top.key.time;
    phase_ = top.key.phase;
    Handler handler = std::move(entry.handler);
    --live_;
    release(top.slot);
    handler();
    return true;
  }
  return false;
}

void EventQueue::run_until(Time end) {
  while (!heap_.empty()) {
    // Peek past tombstones without running anything at or after `end`.
    const Entry& top = heap_.front();
    if (!slots_[top.slot].live) {
      std::pop_heap(heap_.begin(), heap_.end(), Later{});
      release(heap_.back().slot);
      heap_.pop_back();
      continue;
    }
    if (top.key.time >= end) {
      return;
    }
    step();
  }
}

}  // namespace mrta
