"""The base class of allocators written in Python (docs/python.md).

    class Local(mrtasim.Allocator):
        name = "py_local"  # L-Bound: run what fits, postpone the rest

        def robot_turn(self, turn):
            for task in turn.pending():
                if turn.fits(task):
                    turn.run(task)
                else:
                    turn.postpone(task)

The host calls robot_turn(turn) for every robot in the decide phase, and
the optional methods when a subclass defines them: answer(turn, task,
from_robot) for another robot's offer, coordinator_turn(turn) (which makes
the allocator centralised), on_event(event), end_cycle(time),
save_state(path) and load_state(path). Deriving from this class is not
required: any class with robot_turn will do.
"""


class Allocator:
    """An allocator written in Python: a subclass defines robot_turn(turn).

    name: the allocator's name in results (default: the class name); its
        random stream follows it, as a plugin's does.
    parameters: {name: default} of the parameters a run may set (bool, int,
        float or str); they reach __init__ as keyword arguments.
    """

    name = None
    parameters = {}

    def __init__(self, info, **parameters):
        """info: the mrtasim.RunInfo of the run (robots, areas, cycles,
        warmup, laxity, transfer_at_deadline, seed)."""
        self.info = info
        self.parameters = parameters

    def robot_turn(self, turn):
        """Decides the robot's pending tasks: turn.run, turn.postpone,
        turn.offer and turn.award. Tasks left undecided are postponed."""
        raise NotImplementedError("an Allocator subclass defines robot_turn(turn)")
