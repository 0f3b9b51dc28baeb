// P-Auction (`pauction`), model section 6.3: the auction of 6.2 with the
// preemptive branches of the bid function, and the auctioneer bidding in its
// own auction.
//
// A robot's turn:
//   1. run every queued task that fits, in queue order ("as Auction");
//   2. for each remaining task in queue order, hold one auction: broadcast it
//      (the host calls the other robots' `answer`, which uses all three bid
//      branches and flags a bid from a preemptive branch), and compute the
//      auctioneer's own bid locally (no message). The highest valid bid wins,
//      ties uniformly at random from the allocator's stream (choice, 6.2):
//      - the auctioneer itself: the task runs here at once, evicting (5.4)
//        when its own bid came through a preemptive branch; no transfer, the
//        host counts an own win (model 10);
//      - another robot: the task is transferred (5.3), with eviction on the
//        receiver when its bid was preemptive;
//      - nobody: the task is postponed (a failed transfer).
//   Tasks evicted here rejoin the list of tasks still to auction this cycle,
//   in queue order (model 10): the loop re-reads the pending list after every
//   auction and auctions each task at most once per turn.
// A task that may not be offered (already transferred once, or at its
// deadline while transfer.at_deadline is off) gets an auction with the
// auctioneer as the only bidder: no broadcast, no messages (choice).
#include <mrta/policy.hpp>

#include <cstddef>
#include <cstdint>
#include <string>
#include <unordered_set>
#include <vector>

#include "bid.hpp"

namespace {

class PAuction {
 public:
  static constexpr mrta::PluginInfo info{
      "pauction", "P-Auction: auctions with preemptive bids; the auctioneer bids too", "1.0"};
  static constexpr mrta::Parameter params[] = {mrta::bid::kValidBidsParam};

  explicit PAuction(const mrta::Config& config)
      : validity_(mrta::bid::parse_validity(config.get("valid_bids", "any_branch"))),
        transfer_at_deadline_(config.run().transfer_at_deadline != 0) {}

  void robot_turn(mrta::Turn& turn) {
    // 1. Run every queued task that fits, in queue order.
    mrta::bid::run_every_fitting_task(turn);
    // 2. Auction the rest. The pending list is re-read each time: tasks this
    // robot evicts to make room rejoin it, in queue order.
    std::unordered_set<std::uint64_t> auctioned;
    for (;;) {
      const mrta_task* next = nullptr;
      const std::vector<mrta_task> pending = turn.pending();
      for (const mrta_task& task : pending) {
        if (auctioned.count(task.id) == 0) {
          next = &task;
          break;
        }
      }
      if (next == nullptr) {
        return;
      }
      const mrta_task task = *next;
      auctioned.insert(task.id);
      hold_auction(turn, task);
    }
  }

  // A bidder values the task with all three branches of the bid function.
  mrta_answer answer(const mrta::Turn& turn, const mrta_task& task, int /*from*/) {
    return mrta::bid::to_answer(own_bid(turn, task));
  }

 private:
  struct Candidate {
    int robot;
    bool preemptive;
  };

  static mrta::bid::Bid own_bid(const mrta::Turn& turn, const mrta_task& task) {
    const mrta_robot_state self = turn.state();
    return mrta::bid::evaluate(mrta::Turn::free_cpu(self), mrta::Turn::free_mem(self),
                               mrta::bid::load_of(turn.running()), mrta::bid::need_of(task),
                               /*preemptive=*/true);
  }

  [[nodiscard]] bool may_offer(const mrta::Turn& turn, const mrta_task& task) const {
    return task.transferred == 0 && (transfer_at_deadline_ || turn.now() < task.deadline);
  }

  void hold_auction(mrta::Turn& turn, const mrta_task& task) {
    const mrta::bid::Bid mine = own_bid(turn, task);
    std::vector<mrta_answer> answers;
    if (may_offer(turn, task)) {
      answers = turn.offer(task);
    }
    // The auctioneer's own bid takes part like any other (no message).
    mrta_answer own = mrta::bid::to_answer(mine);
    own.robot = turn.robot();
    answers.push_back(own);

    const Candidate winner = pick_winner(turn, answers);
    mrta_status status = MRTA_E_NO_OFFER;
    if (winner.robot == turn.robot()) {
      status = turn.run(task, winner.preemptive);  // an own win: a local run
    } else if (winner.robot >= 0) {
      status = turn.award(task, winner.robot, winner.preemptive);
    }
    if (status != MRTA_OK) {
      turn.postpone(task);  // nobody bought it
    }
  }

  // The robot with the highest valid bid (ties uniformly at random), or
  // robot -1 when no bid is valid.
  [[nodiscard]] Candidate pick_winner(const mrta::Turn& turn,
                                      const std::vector<mrta_answer>& answers) const {
    std::vector<Candidate> best;
    double best_value = 0;
    for (const mrta_answer& answer : answers) {
      const bool from_branch = answer.kind == MRTA_ANSWER_BID;
      if (!mrta::bid::is_valid(from_branch, answer.value, validity_)) {
        continue;
      }
      const Candidate candidate{answer.robot, (answer.flags & MRTA_ANSWER_PREEMPTIVE) != 0};
      if (best.empty() || answer.value > best_value) {
        best.assign(1, candidate);
        best_value = answer.value;
      } else if (answer.value == best_value) {
        best.push_back(candidate);
      }
    }
    if (best.empty()) {
      return Candidate{-1, false};
    }
    return best.size() == 1 ? best.front() : best[turn.random_below(best.size())];
  }

  mrta::bid::Validity validity_;
  bool transfer_at_deadline_;
};

}  // namespace

MRTA_REGISTER_ALLOCATOR(PAuction)
