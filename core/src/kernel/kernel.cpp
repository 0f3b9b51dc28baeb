#include "kernel.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <utility>

namespace mrta {

namespace {

// Enough for the baseline's tasks (4 cycles) without growing.
constexpr std::size_t kInitialWindow = 16;

}  // namespace

EventQueue::EventQueue() : buckets_(kInitialWindow), mask_(kInitialWindow - 1) {}

// Marks a slot whose event is a Handler in handlers_: step() moves the
// callable out before the slot is freed, so this is never called.
void EventQueue::call_handler(void* /*queue*/, std::uint64_t /*slot*/) {}

void EventQueue::scheduled_in_the_past() {
  throw std::logic_error("event scheduled in the past");
}

std::uint32_t EventQueue::new_slot() {
  const auto slot = static_cast<std::uint32_t>(slots_.size());
  if (slot == kNoSlot) {
    throw std::length_error("more than 2^32 - 1 events pending");
  }
  slots_.emplace_back();
  return slot;
}

void EventQueue::place_ahead(Time time, int phase, std::uint32_t slot) {
  grow_window(time);
  if (static_cast<std::uint64_t>(time - now_) <= mask_) {
    place(time, phase, slot);
  } else {
    far_.push_back(Far{EventKey{time, phase, next_sequence_}, slot});
    std::push_heap(far_.begin(), far_.end(), Later{});
  }
}

EventId EventQueue::schedule(Time time, int phase, Handler handler) {
  const EventId id = schedule(time, phase, &call_handler, this);
  const auto slot = static_cast<std::uint32_t>(id & 0xffffffffU);
  if (handlers_.size() <= slot) {
    handlers_.resize(slots_.size());
  }
  handlers_[slot] = std::move(handler);
  return id;
}

void EventQueue::insert_before_later_phases(Bucket& bucket, Entry entry) {
  // Sequence order within a phase is the order of placing; a later phase
  // may already be there (a landing placed after the next cycle's
  // completions, or a later cycle's phases), so the entry goes before those.
  std::vector<Entry>& entries = bucket.entries;
  entries.push_back(entry);
  std::size_t i = entries.size() - 1;
  while (i > bucket.head && entries[i - 1].phase > entry.phase) {
    entries[i] = entries[i - 1];
    --i;
  }
  entries[i] = entry;
}

void EventQueue::grow_window(Time time) {
  const auto ahead = static_cast<std::uint64_t>(time - now_);
  std::size_t size = buckets_.size();
  while (size <= ahead && size < kMaxWindow) {
    size *= 2;
  }
  if (size == buckets_.size()) {
    return;
  }
  std::vector<Bucket> grown(size);
  for (Bucket& bucket : buckets_) {
    if (!bucket.entries.empty()) {
      grown[static_cast<std::size_t>(bucket.time) & (size - 1)] = std::move(bucket);
    }
  }
  buckets_ = std::move(grown);
  mask_ = size - 1;
  take_far();
}

void EventQueue::take_far() {
  // In key order, into buckets that hold no event of their time yet: every
  // event scheduled at such a time so far is in far_.
  while (!far_.empty() && static_cast<std::uint64_t>(far_.front().key.time - now_) <= mask_) {
    std::pop_heap(far_.begin(), far_.end(), Later{});
    const Far far = far_.back();
    far_.pop_back();
    if (slots_[far.slot].live) {
      place(far.key.time, far.key.phase, far.slot);
    } else {
      release(far.slot);
    }
  }
}

bool EventQueue::cancel(EventId id) {
  const auto slot = static_cast<std::uint32_t>(id & 0xffffffffU);
  const auto generation = static_cast<std::uint32_t>(id >> 32U);
  if (slot >= slots_.size() || slots_[slot].generation != generation || !slots_[slot].live) {
    return false;
  }
  // Tombstone: the entry stays queued and is skipped when it comes up.
  slots_[slot].live = false;
  if (slots_[slot].callback == &call_handler) {
    handlers_[slot] = nullptr;
  }
  --live_;
  return true;
}

void EventQueue::release(std::uint32_t slot) {
  Slot& entry = slots_[slot];
  entry.live = false;
  ++entry.generation;
  if (entry.generation == 0) {
    entry.generation = 1;  // keep 0 free so that id 0 never names an event
  }
  entry.argument = free_slot_;
  free_slot_ = slot;
}

bool EventQueue::live_far() {
  while (!far_.empty() && !slots_[far_.front().slot].live) {
    std::pop_heap(far_.begin(), far_.end(), Later{});
    release(far_.back().slot);
    far_.pop_back();
  }
  return !far_.empty();
}

bool EventQueue::run_next(Time end) {
  Time time = 0;
  Entry entry{};
  Bucket* found = nullptr;
  // The window holds times [now_, now_ + size): the first bucket with a
  // live entry from now_ on holds the next event. (A bucket is cleared when
  // its last entry is taken, so the scan mostly meets empty vectors.)
  for (auto t = static_cast<std::size_t>(now_); in_buckets_ > 0 && found == nullptr; ++t) {
    Bucket& bucket = buckets_[t & mask_];
    std::vector<Entry>& entries = bucket.entries;
    while (bucket.head < entries.size()) {
      const std::uint32_t slot = entries[bucket.head].slot;
      if (slots_[slot].live) {
        found = &bucket;
        break;
      }
      release(slot);  // a tombstone
      ++bucket.head;
      --in_buckets_;
    }
    if (found == nullptr && !entries.empty()) {
      entries.clear();
      bucket.head = 0;
    }
  }
  if (found != nullptr) {
    if (found->time >= end) {
      return false;
    }
    time = found->time;
    entry = found->entries[found->head++];
    --in_buckets_;
    if (found->head == found->entries.size()) {
      found->entries.clear();
      found->head = 0;
    }
  } else {
    // The window is empty: the next event is the first of far_, if any.
    if (!live_far() || far_.front().key.time >= end) {
      return false;
    }
    std::pop_heap(far_.begin(), far_.end(), Later{});
    const Far far = far_.back();
    far_.pop_back();
    time = far.key.time;
    entry = Entry{far.key.phase, far.slot};
  }
  if (time != now_) {
    now_ = time;
    if (!far_.empty()) {
      take_far();  // the window moved on: the times it reaches now
    }
  }
  phase_ = entry.phase;
  const Slot slot = slots_[entry.slot];
  --live_;
  if (slot.callback == &call_handler) {
    Handler handler = std::move(handlers_[entry.slot]);
    handlers_[entry.slot] = nullptr;
    release(entry.slot);
    handler();
  } else {
    release(entry.slot);
    slot.callback(slot.context, slot.argument);
  }
  return true;
}

bool EventQueue::step() {
  return run_next(std::numeric_limits<Time>::max());
}

void EventQueue::run_until(Time end) {
  while (run_next(end)) {
  }
}

}  // namespace mrta
