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
  // `warmup`: the first cycle of the summary's window. `keep_records`:
  // whether every cycle's record is kept for the outputs (cycles.csv);
  // the summary needs none of them (a sweep keeps none: its run files
  // hold the summary only).
  Metrics(Time cycles, Time warmup, bool keep_records)
      : warmup_(warmup), keep_records_(keep_records) {
    if (keep_records_) {
      records_.reserve(static_cast<std::size_t>(cycles));
    }
  }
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
  [[nodiscard]] Summary summarise(const World& world, std::uint64_t decision_calls,
                                  const DecisionTimes& decision_times, bool timed) const;

 private:
  static std::size_t index(const Task& task) { return static_cast<std::size_t>(task.priority - 1); }

  // The window's sums so far (model 8): its cycles at or after warmup_.
  void add_to_window(const CycleRecord& record);

  Time warmup_;
  bool keep_records_;
  CycleRecord current_;
  std::vector<CycleRecord> records_;  // with keep_records_ only
  Summary window_;  // the window's sums (the Summary fields add_to_window adds to)
  std::size_t window_cycles_ = 0;
  double window_up_ = 0;  // robot-cycles up in the window
};

}  // namespace mrta

#endif  // MRTA_METRICS_HPP
