"""Auction (`auction`, model section 6.2) written in Python: run what fits,
sell the rest by sequential single-item auctions, postpone what nobody buys.

A robot's turn:
  1. run every queued task that fits, in queue order;
  2. for each remaining task in order, offer it to the robots in range, each
     of which bids with the non-preemptive branch of the bid function:
     free CPU + free memory when the task fits strictly in them, else no
     bid; transfer it to the highest valid bid, ties broken uniformly from
     the allocator's stream;
  3. postpone the tasks nobody bought (and the ones that may not move: a
     task already transferred once, or at its deadline while
     transfer.at_deadline is off).

It gives the C++ plugin's exact results when it runs under the same name
(python/tests/test_allocators.py).
"""
import mrtasim

NO_BID = -2.0  # the value of the bid function's last branch


class Auction(mrtasim.Allocator):
    """Auction in Python: run what fits, sell the rest by sequential single-item auctions"""

    name = "py_auction"
    parameters = {"valid_bids": "any_branch"}

    def __init__(self, info, valid_bids="any_branch"):
        super().__init__(info, valid_bids=valid_bids)
        if valid_bids not in ("any_branch", "above_sentinel"):
            raise ValueError(f'valid_bids: {valid_bids!r} is not "any_branch" or "above_sentinel"')
        self.above_sentinel = valid_bids == "above_sentinel"

    def robot_turn(self, turn):
        # 1. Run every queued task that fits, in queue order.
        for task in turn.pending():
            if turn.fits(task):
                turn.run(task)
        # 2. Auction the rest. Transfers do not change the auctioneer's own
        # resources, so the remaining list is stable.
        for task in turn.pending():
            if not self.may_offer(turn, task):
                turn.postpone(task)
                continue
            winner = self.pick_winner(turn, turn.offer(task))
            if winner < 0 or turn.award(task, winner) != mrtasim.OK:
                turn.postpone(task)  # 3. nobody bought it: a failed transfer

    def answer(self, turn, task, from_robot):
        # The non-preemptive branch of the bid (model 6.2; strict, as published).
        state = turn.state()
        free_cpu, free_mem = state.free_cpu, state.free_mem
        if free_cpu > task.cpu and free_mem > task.mem:
            return mrtasim.Answer(mrtasim.Answer.BID, free_cpu + free_mem)
        return mrtasim.Answer(mrtasim.Answer.NO_BID, NO_BID)

    def may_offer(self, turn, task):
        return not task.transferred and (self.info.transfer_at_deadline or turn.now < task.deadline)

    def pick_winner(self, turn, answers):
        """The robot with the highest valid bid, ties uniformly at random; -1
        when no bid is valid."""
        best, best_value = [], 0.0
        for answer in answers:
            if answer.kind != mrtasim.Answer.BID:
                continue
            if self.above_sentinel and not answer.value > NO_BID:
                continue
            if not best or answer.value > best_value:
                best, best_value = [answer.robot], answer.value
            elif answer.value == best_value:
                best.append(answer.robot)
        if not best:
            return -1
        return best[0] if len(best) == 1 else best[turn.random_below(len(best))]


if __name__ == "__main__":
    print(mrtasim.run("scenarios/baseline.toml", allocators=["auction", Auction]).table())
