"""L-Bound (`local`, model section 6.1) written in Python: no communication;
each robot goes through its queue in order, runs every task that fits and
postpones the rest.

It gives the C++ plugin's exact results when it runs under the same name
(tests: python/tests/test_allocators.py):

    import mrtasim
    from local import Local
    mrtasim.run("scenarios/baseline.toml", allocators=[("local", Local)])
"""
import mrtasim


class Local(mrtasim.Allocator):
    """L-Bound in Python: run what fits, postpone the rest"""

    name = "py_local"

    def robot_turn(self, turn):
        # pending() is already in queue order: priority, deadline, arrival.
        for task in turn.pending():
            if turn.fits(task):
                turn.run(task)
            else:
                turn.postpone(task)  # fails it when its deadline is reached


if __name__ == "__main__":
    print(mrtasim.run("scenarios/baseline.toml", allocators=["local", Local]).table())
