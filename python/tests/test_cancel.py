"""Ctrl-C cancels a run through the engine's cancellation token: the
simulations stop between cycles (in the child processes too) and
KeyboardInterrupt reaches Python."""
from conftest import interrupted

PROGRAM = """
import sys, mrtasim
print("started", flush=True)
try:
    # Far too long to finish while the test waits (about 10 s of a fast
    # machine; 200,000 cycles once took under the 1 s wait): only a cancel
    # ends it.
    mrtasim.run(sys.argv[1], allocators=["local"], replications=1, set={"cycles": 2000000},
                jobs=1)
except KeyboardInterrupt:
    print("interrupted", flush=True)
    sys.exit(7)
print("finished", flush=True)
"""


def test_ctrl_c_cancels(baseline):
    status, out, err = interrupted(PROGRAM, baseline)
    assert status == 7, err
    assert "interrupted" in out
