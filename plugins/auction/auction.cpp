// Auction (`auction`), model section 6.2: market based, no preemption.
//
// A robot's turn (6.2):
//   1. run every queued task that fits, in queue order;
//   2. for each remaining task in order, hold one sequential single-item
//      auction: broadcast the task to the robots in range (the host calls
//      their `answer`), collect the bids of the published bid function
//      (non-preemptive branch only), and transfer the task (5.3) to the
//      highest valid bid, ties broken uniformly at random from the
//      allocator's stream (documented choice);
//   3. postpone the tasks nobody bought (the host counts the failed transfer).
// A task that may not be offered (already transferred once, or at its
// deadline while transfer.at_deadline is off, model 10) is postponed.
#include <mrta/policy.hpp>

#include <cstddef>
#include <string>
#include <vector>

#include "bid.hpp"

namespace {

class Auction {
 public:
  static constexpr mrta::PluginInfo info{
      "auction", "Auction: run what fits, sell the rest by sequential single-item auctions", "1.0"};
  static constexpr mrta::Parameter params[] = {mrta::bid::kValidBidsParam};

  explicit Auction(const mrta::Config& config)
      : validity_(mrta::bid::parse_validity(config.get("valid_bids", "any_branch"))),
        transfer_at_deadline_(config.run().transfer_at_deadline != 0) {}

  void robot_turn(mrta::Turn& turn) {
    // 1. Run every queued task that fits, in queue order.
    // 2. Auction the rest, in queue order. Transfers do not change the
    // auctioneer's own resources, so the remaining list is stable.
    for (const mrta_task& task : mrta::bid::run_every_fitting_task(turn, pending_)) {
      if (!may_offer(turn, task)) {
        turn.postpone(task);
        continue;
      }
      const mrta_answer* winner =
          mrta::bid::highest_valid(turn.offer(task, answers_), validity_,
                                   [&](std::size_t n) { return turn.random_below(n); });
      if (winner == nullptr || turn.award(task, winner->robot) != MRTA_OK) {
        // 3. Nobody bought it: a failed transfer, the task is postponed.
        turn.postpone(task);
      }
    }
  }

  // A bidder values the task with the non-preemptive branch of the bid,
  // which looks at free resources only: the running tasks are never listed.
  mrta_answer answer(const mrta::Turn& turn, const mrta_task& task, int /*from*/) {
    const mrta_robot_state self = turn.state();
    const mrta::bid::Bid bid = mrta::bid::evaluate_with(
        mrta::Turn::free_cpu(self), mrta::Turn::free_mem(self), [] { return mrta::bid::Load{}; },
        mrta::bid::need_of(task), /*preemptive=*/false);
    // A task with GPU needs: the GPU rule of the bid (bid.hpp, with_gpu).
    return mrta::bid::to_answer(mrta::bid::with_gpu(bid, turn, task));
  }

 private:
  [[nodiscard]] bool may_offer(const mrta::Turn& turn, const mrta_task& task) const {
    return task.transferred == 0 && (transfer_at_deadline_ || turn.now() < task.deadline);
  }

  mrta::bid::Validity validity_;
  bool transfer_at_deadline_;
  // Kept from turn to turn so that a turn allocates nothing (the spans that
  // fill them are read before the next fill).
  std::vector<mrta_task> pending_;
  std::vector<mrta_answer> answers_;
};

}  // namespace

MRTA_REGISTER_ALLOCATOR(Auction)
