// P-Auction (`pauction`), model section 6.3: the auction of 6.2 with the
// preemptive branches of the bid function, and the auctioneer bidding in its
// own auction.
//
// A robot's turn:
//   1. run every queued task that fits, in queue order ("as Auction"; knob
//      `run_fitting_first`, default true: with false this step is skipped
//      and every queued task goes to step 2, so the auctioneer bids for its
//      own fitting tasks against the others before it has decided its queue);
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

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "bid.hpp"

namespace {

class PAuction {
 public:
  static constexpr mrta::PluginInfo info{
      "pauction", "P-Auction: auctions with preemptive bids; the auctioneer bids too", "1.0"};
  static constexpr mrta::Parameter params[] = {
      mrta::bid::kValidBidsParam,
      mrta::Parameter::boolean("run_fitting_first", "true",
                               "step 1 of 6.2 (\"as Auction\", 6.3): run every queued task "
                               "that fits before any auction (true), or auction every "
                               "queued task, the auctioneer bidding too (false)")};

  explicit PAuction(const mrta::Config& config)
      : validity_(mrta::bid::parse_validity(config.get("valid_bids", "any_branch"))),
        transfer_at_deadline_(config.run().transfer_at_deadline != 0),
        run_fitting_first_(config.get("run_fitting_first", true)) {}

  void robot_turn(mrta::Turn& turn) {
    // The auctioneer's own resources and running load, read from the host
    // again only after it ran a task (mrta::bid::OwnRobot).
    mrta::bid::OwnRobot self(turn);
    // 1. Run every queued task that fits, in queue order (unless the knob
    // skips it: then a fitting task is auctioned too, and runs here only if
    // the auctioneer's own bid wins).
    std::span<const mrta_task> pending =
        run_fitting_first_ ? mrta::bid::run_every_fitting_task(turn, pending_, self)
                           : turn.pending(pending_);
    // 2. Auction the rest in queue order, each task at most once per turn.
    // An auction decides its task and leaves the others pending and in
    // order, unless the auctioneer evicted its own running tasks to win it:
    // those rejoin the list in queue order (model 10), so only then is the
    // list read again, skipping the tasks already auctioned. This is the
    // published loop that re-reads the list after every auction, without
    // the quadratic reading.
    auctioned_.clear();
    bool read_again = false;
    std::size_t next = 0;
    while (next < pending.size()) {
      // By reference: the buffer is read again only after the auction.
      // (A copy read back in wide pieces what the host had just written
      // field by field: a store-forwarding stall per task.)
      const mrta_task& task = pending[next++];
      if (read_again &&
          std::find(auctioned_.begin(), auctioned_.end(), task.id) != auctioned_.end()) {
        continue;
      }
      auctioned_.push_back(task.id);
      if (hold_auction(turn, self, task)) {
        read_again = true;
        pending = turn.pending(pending_);
        next = 0;
      }
    }
  }

  // A bidder values the task with all three branches of the bid function.
  mrta_answer answer(const mrta::Turn& turn, const mrta_task& task, int /*from*/) {
    // Written by state(out): the host's, or zeros when it refuses.
    mrta_robot_state state;  // NOLINT(cppcoreguidelines-pro-type-member-init): see above
    turn.state(state);
    const mrta::bid::Bid bid = mrta::bid::evaluate_with(
        mrta::Turn::free_cpu(state), mrta::Turn::free_mem(state),
        [&] { return mrta::bid::load_of(turn.running_load()); }, mrta::bid::need_of(task),
        /*preemptive=*/true);
    return mrta::bid::to_answer(mrta::bid::with_gpu(bid, turn, task));
  }

 private:
  // The running tasks' load is asked for only when a preemptive branch
  // needs it.
  static mrta::bid::Bid own_bid(mrta::bid::OwnRobot& self, const mrta_task& task) {
    const mrta_robot_state& state = self.state();
    const mrta::bid::Bid bid = mrta::bid::evaluate_with(
        mrta::Turn::free_cpu(state), mrta::Turn::free_mem(state),
        [&] { return mrta::bid::load_of(self.running_load()); }, mrta::bid::need_of(task),
        /*preemptive=*/true);
    // A task with GPU needs: the GPU rule of the bid (bid.hpp, with_gpu).
    return self.with_gpu(bid, task);
  }

  [[nodiscard]] bool may_offer(const mrta::Turn& turn, const mrta_task& task) const {
    return task.transferred == 0 && (transfer_at_deadline_ || turn.now() < task.deadline);
  }

  // Holds the auction of `task`; true when the auctioneer won it through a
  // preemptive branch, so that its own running tasks may have been evicted.
  bool hold_auction(mrta::Turn& turn, mrta::bid::OwnRobot& self, const mrta_task& task) {
    const mrta::bid::Bid mine = own_bid(self, task);
    std::size_t count = 0;
    if (may_offer(turn, task)) {
      count = turn.offer(task, answers_).size();
    }
    // The auctioneer's own bid takes part like any other (no message), last.
    if (answers_.size() <= count) {
      answers_.resize(count + 1);
    }
    mrta_answer own = mrta::bid::to_answer(mine);
    own.robot = turn.robot();
    answers_[count] = own;

    const mrta_answer* winner =
        mrta::bid::highest_valid(std::span<const mrta_answer>(answers_.data(), count + 1),
                                 validity_, [&](std::size_t n) { return turn.random_below(n); });
    mrta_status status = MRTA_E_NO_OFFER;
    bool evicted_own = false;
    if (winner != nullptr) {
      const bool preemptive = (winner->flags & MRTA_ANSWER_PREEMPTIVE) != 0;
      if (winner->robot == turn.robot()) {
        status = turn.run(task, preemptive);  // an own win: a local run
        self.ran();
        evicted_own = preemptive;
      } else {
        status = turn.award(task, winner->robot, preemptive);
      }
    }
    if (status != MRTA_OK) {
      turn.postpone(task);  // nobody bought it
    }
    return evicted_own;
  }

  mrta::bid::Validity validity_;
  bool transfer_at_deadline_;
  bool run_fitting_first_;
  // Kept from turn to turn so that a turn allocates nothing; an answer,
  // called in the middle of a turn, touches none of them.
  std::vector<mrta_task> pending_;
  std::vector<mrta_answer> answers_;
  std::vector<std::uint64_t> auctioned_;
};

}  // namespace

MRTA_REGISTER_ALLOCATOR(PAuction)
