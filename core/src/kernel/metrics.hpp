// Metrics of model section 8, gathered by observing the world and the host.
#ifndef MRTA_METRICS_HPP
#define MRTA_METRICS_HPP

#include <array>
#include <cstdint>
#include <utility>
#include <vector>

#include <mrta/results.hpp>

#include "decision_times.hpp"
#include "world.hpp"

namespace mrta {

// Counts world events into the current cycle's record.
class Metrics final : public WorldObserver {
 public:
  explicit Metrics(Time cycles) { records_.reserve(static_cast<std::size_t>(cycles)); }
  void on_arrival(const Task& /*task*/) override { ++current_.arrived; }
  void on_complete(const Task& task) override { ++current_.completed[index(task)]; }
  void on_fail(const Task& task) override {
    ++current_.failed[index(task)];
    if (task.lost) {
      ++current_.lost;
    }
  }
  void on_preempt(const Task& /*task*/) override { ++current_.preemptions; }
  void on_transfer(const Task& /*task*/, int /*from*/) override { ++current_.transfers_succeeded; }
  void on_return(const Task& /*task*/, int /*from*/) override { ++current_.returned; }

  void transfer_failed() { ++current_.transfers_failed; }
  void own_win() { ++current_.own_wins; }
  // Messages sent; `delivered` of them arrived (`late` of those late).
  void messages(std::uint64_t count) { messages(count, count, 0); }
  void messages(std::uint64_t sent, std::uint64_t delivered, std::uint64_t late) {
    current_.messages += sent;
    current_.messages_delivered += delivered;
    current_.messages_late += late;
  }
  void invalid_action() { ++current_.invalid_actions; }

  // Records the cycle: loads and queue sizes from the world. What happens
  // after it (the next cycle's finish phase first) counts for the next cycle.
  void sample(const World& world);

  // The records handed over at the end of a run (no second copy of them
  // next to the first: 208 bytes per cycle, 16 MB at 80,000 cycles).
  [[nodiscard]] std::vector<CycleRecord> take_records() { return std::move(records_); }
  // decision_times: their wall-clock times when timed (else empty).
  [[nodiscard]] Summary summarise(const World& world, Time warmup, std::uint64_t decision_calls,
                                  const DecisionTimes& decision_times, bool timed) const;

 private:
  static std::size_t index(const Task& task) { return static_cast<std::size_t>(task.priority - 1); }

  CycleRecord current_;
  std::vector<CycleRecord> records_;
};

}  // namespace mrta

#endif  // MRTA_METRICS_HPP
