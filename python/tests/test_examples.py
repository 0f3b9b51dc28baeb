"""The PyTorch examples (examples/python/train_*_torch.py) in --quick mode:
each runs as its own process, exits 0 and writes a learning curve whose
every number is finite (docs/python.md, "Learning in PyTorch")."""
import csv
import math
import os
import subprocess
import sys

import pytest

from conftest import SOURCE

EXAMPLES = SOURCE / "examples" / "python"
COMMON = ("episode", "replication", "cycles", "decisions", "updates", "reward",
          "completed_window", "failed_window", "invalid_actions", "learn_s", "cpu_s", "wall_s",
          "total_s")
# A --quick run: 2 episodes of 60 cycles (learning_common.QUICK_SET).
QUICK_EPISODES, QUICK_CYCLES = 2, 60


def torch_or_skip():
    try:
        import torch  # noqa: F401
    except ImportError as error:
        pytest.skip(f"PyTorch is not importable by {sys.executable} ({error}); Debian: "
                    "apt-get install python3-torch")


def run_example(script, *options):
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (env.get("PYTHONPATH"), str(EXAMPLES)) if p)
    return subprocess.run([sys.executable, str(EXAMPLES / script), *options], env=env,
                          capture_output=True, text=True, timeout=300)


def read_curve(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], [dict(zip(rows[0], row)) for row in rows[1:]]


@pytest.mark.parametrize("script, extra", [("train_dqn_torch.py", "epsilon_mean"),
                                           ("train_pg_torch.py", "entropy")])
def test_quick_run_writes_a_finite_learning_curve(script, extra, tmp_path, baseline):
    torch_or_skip()
    out = tmp_path / "curve.csv"
    done = run_example(script, "--quick", "--scenario", str(baseline), "--seed", "3",
                       "--out", str(out))
    assert done.returncode == 0, done.stderr
    assert "episode 1:" in done.stderr  # the progress lines
    columns, rows = read_curve(out)
    assert tuple(columns) == COMMON + (extra,)
    assert [int(r["episode"]) for r in rows] == list(range(QUICK_EPISODES))
    for row in rows:
        values = {c: float(v) for c, v in row.items()}
        assert all(math.isfinite(v) for v in values.values()), row
        assert values["cycles"] == QUICK_CYCLES
        assert values["decisions"] > 0 and values["updates"] > 0
        assert 0 < values["completed_window"] and values["failed_window"] >= 0
        # The learners draw from the observation's mask only.
        assert values["invalid_actions"] == 0
        assert 0 <= values["learn_s"] <= values["wall_s"] <= values["total_s"]
    # The decisions count the steps of a whole run: the second episode is a
    # new trace (replication 1), not a repeat of the first.
    assert rows[0]["replication"] == "0" and rows[1]["replication"] == "1"


def test_dqn_is_reproducible_with_its_seed(tmp_path, baseline):
    torch_or_skip()
    curves = []
    for name in ("a.csv", "b.csv"):
        out = tmp_path / name
        done = run_example("train_dqn_torch.py", "--quick", "--scenario", str(baseline),
                           "--set", "cycles=30", "--set", "warmup=10", "--out", str(out))
        assert done.returncode == 0, done.stderr
        _, rows = read_curve(out)
        curves.append([{k: v for k, v in r.items() if not k.endswith("_s")} for r in rows])
    assert curves[0] == curves[1]
    assert float(curves[0][0]["cycles"]) == 30  # --set applies after --quick's


@pytest.mark.parametrize("script", ["train_dqn_torch.py", "train_pg_torch.py"])
def test_bad_input_exits_non_zero(script, tmp_path):
    torch_or_skip()
    missing = run_example(script, "--quick", "--scenario", str(tmp_path / "none.toml"))
    assert missing.returncode == 1
    assert "none.toml" in missing.stderr
    usage = run_example(script, "--episodes", "0")
    assert usage.returncode == 2 and "--episodes" in usage.stderr


@pytest.mark.parametrize("script", ["train_dqn_torch.py", "train_pg_torch.py",
                                    "plot_learning.py"])
def test_help(script):
    done = run_example(script, "--help")
    assert done.returncode == 0
    assert "--scenario" in done.stdout and "--out" in done.stdout
