#include "metrics.hpp"

#include <algorithm>
#include <cmath>

namespace mrta {

void Metrics::sample(const World& world) {
  double cpu_payload = 0, cpu_overhead = 0, mem_payload = 0, mem_overhead = 0;
  for (int r = 0; r < world.robot_count(); ++r) {
    const Robot& robot = world.robot(r);
    cpu_payload += 100.0 * robot.cpu_running / robot.cpu_capacity;
    cpu_overhead += 100.0 * robot.cpu_reserved / robot.cpu_capacity;
    mem_payload += 100.0 * robot.mem_running / robot.mem_capacity;
    mem_overhead += 100.0 * robot.mem_reserved / robot.mem_capacity;
  }
  const double n = world.robot_count();
  current_.cpu_payload = cpu_payload / n;
  current_.cpu_overhead = cpu_overhead / n;
  current_.mem_payload = mem_payload / n;
  current_.mem_overhead = mem_overhead / n;
  const World::Counts counts = world.counts();
  current_.queued = counts.queued;
  current_.reserved = counts.reserved;
  current_.running = counts.running;
  current_.robots_up = static_cast<std::uint64_t>(world.robots_up());
  if (current_.cycle >= warmup_) {
    add_to_window(current_);
  }
  if (keep_records_) {
    records_.push_back(current_);
  }
  const Time next = current_.cycle + 1;
  current_ = CycleRecord{};
  current_.cycle = next;
}

void Metrics::add_to_window(const CycleRecord& r) {
  // Summed cycle by cycle in cycle order, as a loop over the kept records
  // at the end would: the same additions in the same order, so the same
  // bits, without keeping a record per cycle.
  Summary& s = window_;
  ++window_cycles_;
  for (std::size_t p = 0; p < 3; ++p) {
    s.window_completed[p] += r.completed[p];
    s.window_failed[p] += r.failed[p];
  }
  s.cpu_payload += r.cpu_payload;
  s.cpu_overhead += r.cpu_overhead;
  s.mem_payload += r.mem_payload;
  s.mem_overhead += r.mem_overhead;
  s.transfers_succeeded += r.transfers_succeeded;
  s.transfers_failed += r.transfers_failed;
  s.own_wins += r.own_wins;
  s.preemptions += r.preemptions;
  s.messages += r.messages;
  s.invalid_actions += r.invalid_actions;
  s.lost += r.lost;
  s.returned += r.returned;
  window_up_ += static_cast<double>(r.robots_up);
  s.messages_delivered += r.messages_delivered;
  s.messages_late += r.messages_late;
}

Summary Metrics::summarise(const World& world, std::uint64_t decision_calls,
                           const DecisionTimes& decision_times, bool timed) const {
  Summary s = window_;
  const World::Counts counts = world.counts();
  s.arrived = counts.arrived;
  s.completed = counts.completed;
  s.failed = counts.failed;
  s.pending_at_end = counts.queued + counts.reserved + counts.running;
  const std::size_t window = window_cycles_;
  const double up = window_up_;  // robot-cycles up in the window
  if (window > 0) {
    const auto n = static_cast<double>(window);
    s.availability = 100.0 * up / (n * world.robot_count());
    s.cpu_payload /= n;
    s.cpu_overhead /= n;
    s.mem_payload /= n;
    s.mem_overhead /= n;
  }
  s.timed = timed;
  s.decision_calls = decision_calls;
  if (timed && decision_times.count() > 0) {
    s.decision_mean_us = decision_times.mean_us();
    // Nearest-rank 99th percentile (within 0.4 %: decision_times.hpp).
    s.decision_p99_us = decision_times.quantile_us(0.99);
  }
  return s;
}

}  // namespace mrta
