"""Shared fixtures of the Python tests (CTest runs them with the build's
package on PYTHONPATH and MRTASIM_SOURCE_DIR set)."""
import os
import pathlib
import signal
import subprocess
import sys
import time

import pytest

SOURCE = pathlib.Path(os.environ.get("MRTASIM_SOURCE_DIR",
                                     pathlib.Path(__file__).resolve().parents[2]))


@pytest.fixture
def baseline():
    return SOURCE / "scenarios" / "baseline.toml"


@pytest.fixture
def fixtures():
    """The folder of the broken-plugin fixtures, when the build has them."""
    folder = os.environ.get("MRTASIM_FIXTURE_DIR")
    if not folder or not pathlib.Path(folder).is_dir():
        pytest.skip("the broken-plugin fixtures are not built (MRTASIM_FIXTURE_DIR)")
    return pathlib.Path(folder)


def interrupted(program, *args):
    """Runs `program` (Python source) with `args` in a fresh interpreter,
    sends it SIGINT a second after it printed "started", and returns
    (exit status, stdout, stderr)."""
    process = subprocess.Popen([sys.executable, "-c", program, *map(str, args)],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert process.stdout.readline().strip() == "started"
    time.sleep(1.0)
    process.send_signal(signal.SIGINT)
    try:
        out, err = process.communicate(timeout=120)
    except subprocess.TimeoutExpired:
        process.kill()
        raise AssertionError("the program did not stop after SIGINT")
    return process.returncode, out, err
