// Metrics of model section 8, gathered by observing the world and the host.
#ifndef MRTA_METRICS_HPP
#define MRTA_METRICS_HPP

#include <array>
#include <cstdint>
#include <vector>

#include "world.hpp"

namespace mrta {

// Everything recorded for one cycle (one row of cycles.csv).
struct CycleRecord {
  Time cycle = 0;
  std::uint64_t arrived = 0;
  std::array<std::uint64_t, 3> completed{};  // by priority 1..3
  std::array<std::uint64_t, 3> failed{};
  std::uint64_t queued = 0;    // at the end of the cycle
  std::uint64_t reserved = 0;  // incoming transfers
  std::uint64_t running = 0;
  // In % of a robot's capacity, averaged over robots, sampled after decide.
  double cpu_payload = 0, cpu_overhead = 0, mem_payload = 0, mem_overhead = 0;
  std::uint64_t transfers_succeeded = 0;
  std::uint64_t transfers_failed = 0;
  std::uint64_t own_wins = 0;  // an auctioneer won its own auction (local run)
  std::uint64_t preemptions = 0;
  std::uint64_t messages = 0;
  std::uint64_t invalid_actions = 0;  // refused requests of the allocator

  bool operator==(const CycleRecord&) const = default;
};

struct Summary {
  // Over the whole run.
  std::uint64_t arrived = 0, completed = 0, failed = 0, pending_at_end = 0;
  // Over the window [warmup, cycles).
  std::array<std::uint64_t, 3> window_completed{};
  std::array<std::uint64_t, 3> window_failed{};
  double cpu_payload = 0, cpu_overhead = 0, mem_payload = 0, mem_overhead = 0;
  std::uint64_t transfers_succeeded = 0, transfers_failed = 0, own_wins = 0, preemptions = 0,
                messages = 0, invalid_actions = 0;
  // Wall clock per allocator call (robot or coordinator turn), microseconds.
  bool timed = false;
  std::uint64_t decision_calls = 0;
  double decision_mean_us = 0, decision_p99_us = 0;
};

// Counts world events into the current cycle's record.
class Metrics final : public WorldObserver {
 public:
  explicit Metrics(Time cycles) { records_.reserve(static_cast<std::size_t>(cycles)); }
  void on_arrival(const Task& /*task*/) override { ++current_.arrived; }
  void on_complete(const Task& task) override { ++current_.completed[index(task)]; }
  void on_fail(const Task& task) override { ++current_.failed[index(task)]; }
  void on_preempt(const Task& /*task*/) override { ++current_.preemptions; }
  void on_transfer(const Task& /*task*/, int /*from*/) override { ++current_.transfers_succeeded; }

  void transfer_failed() { ++current_.transfers_failed; }
  void own_win() { ++current_.own_wins; }
  void messages(std::uint64_t count) { current_.messages += count; }
  void invalid_action() { ++current_.invalid_actions; }

  // Records the cycle: loads and queue sizes from the world. What happens
  // after it (the next cycle's finish phase first) counts for the next cycle.
  void sample(const World& world);

  [[nodiscard]] const std::vector<CycleRecord>& records() const { return records_; }
  [[nodiscard]] Summary summarise(const World& world, Time warmup,
                                  std::vector<double> decision_times_us, bool timed) const;

 private:
  static std::size_t index(const Task& task) { return static_cast<std::size_t>(task.priority - 1); }

  CycleRecord current_;
  std::vector<CycleRecord> records_;
};

}  // namespace mrta

#endif  // MRTA_METRICS_HPP
