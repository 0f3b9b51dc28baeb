"""Shared fixtures of the Python tests (CTest runs them with the build's
package on PYTHONPATH and MRTASIM_SOURCE_DIR set)."""
import os
import pathlib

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
