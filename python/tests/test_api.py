"""The Python API over the C++ engine: scenarios, runs, results, sweeps,
plugins (docs/python.md)."""
import csv
import io
import json
import subprocess
import sys

import pytest

numpy = pytest.importorskip("numpy")

import mrtasim  # noqa: E402

SHORT = {"cycles": 120, "warmup": 20}


def test_scenario_load_and_fields(baseline):
    scenario = mrtasim.Scenario.load(baseline, set={"robots": 5, "transfer.range": "all"})
    assert scenario.name == "baseline"
    assert scenario.robots == 5
    assert scenario.cycles == 800
    assert scenario.allocators[:2] == ["local", "auction"]
    assert scenario.file.endswith("baseline.toml")
    scenario.cycles = 100
    assert scenario.cycles == 100
    listed = mrtasim.Scenario.load(baseline,
                                   set=["cycles=50", "warmup=5", "allocators=[\"local\"]"])
    assert listed.cycles == 50 and listed.allocators == ["local"]


def test_scenario_from_toml():
    scenario = mrtasim.Scenario.from_toml('name = "tiny"\ncycles = 30\nwarmup = 5\nrobots = 3\n'
                                          'allocators = ["local"]\n', name="tiny.toml")
    assert (scenario.name, scenario.robots, scenario.file) == ("tiny", 3, None)


def test_run_matches_the_tool_byte_for_byte(baseline, tmp_path):
    result = mrtasim.run(baseline, allocators=["local", "auction"], replications=2, jobs=2,
                         set=SHORT)
    result.write(tmp_path / "py")
    tool = SOURCE_TOOL()
    subprocess.run([tool, "run", str(baseline), "--allocators", "local,auction",
                    "--replications", "2", "--set", "cycles=120", "--set", "warmup=20",
                    "--no-timing", "--quiet", "--out", str(tmp_path / "tool")], check=True)
    for name in ["summary.json", "cycles.csv", "runs.csv", "aggregate.csv", "paired.csv",
                 "cycles_all.csv"]:
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "tool" / name).read_bytes(), name


def SOURCE_TOOL():
    import os
    tool = os.environ.get("MRTASIM_TOOL")
    if not tool:
        pytest.skip("MRTASIM_TOOL is not set")
    return tool


def test_result_values(baseline):
    result = mrtasim.run(baseline, allocators=["local", "central"], replications=3, set=SHORT)
    assert result.allocators == ["local", "central"]
    assert result.replications == 3 and len(result.seeds) == 3
    assert not result.cancelled and result.failures == []
    summaries = result.summaries()
    assert len(summaries) == 6
    for s in summaries:
        # Conservation (model section 8).
        assert s["arrived"] == s["completed"] + s["failed"] + s["pending_at_end"]
        assert s["decision_mean_us"] is None  # untimed
    row = [s for s in summaries if s["allocator"] == "local" and s["replication"] == 1][0]
    assert result.summary("local", 1) == {k: v for k, v in row.items()
                                          if k not in ("allocator", "replication", "seed")}
    # The aggregates are those of the files.
    files = result.files()
    rows = list(csv.DictReader(io.StringIO(files["aggregate.csv"])))
    by_key = {(a["allocator"], a["metric"]): a for a in result.aggregates()}
    for row in rows:
        a = by_key[(row["allocator"], row["metric"])]
        assert a["n"] == int(row["n"])
        if a["mean"] is not None:
            assert a["mean"] == pytest.approx(float(row["mean"]), rel=1e-5, abs=1e-6)
    pairs = result.paired()
    assert {(p["allocator_a"], p["allocator_b"]) for p in pairs} == {("local", "central")}
    summary = json.loads(files["summary.json"])
    assert summary["format_version"] == mrtasim.FORMAT_VERSION
    assert "local" in result.table() and "central" in result.table()


def test_cycles_are_a_numpy_view(baseline):
    result = mrtasim.run(baseline, allocators=["local"], set=SHORT)
    cycles = result.cycles("local")
    assert isinstance(cycles, numpy.ndarray)
    assert cycles.shape == (120,)
    assert list(cycles["cycle"]) == list(range(120))
    assert not cycles.flags.writeable
    assert not cycles.flags.owndata  # a view of the C++ records
    completed = cycles["completed_1"] + cycles["completed_2"] + cycles["completed_3"]
    assert int(completed.sum()) == result.summary("local")["completed"]
    # Every row is cycles.csv's, column by column.
    rows = list(csv.DictReader(io.StringIO(result.files()["cycles.csv"])))
    assert len(rows) == len(cycles)
    for row, record in zip(rows, cycles):
        for name in cycles.dtype.names:
            assert float(row[name]) == pytest.approx(float(record[name]), abs=1e-6), name
    del result  # the view keeps the records alive
    assert int(cycles["arrived"].sum()) > 0


def test_to_pandas(baseline):
    pandas = pytest.importorskip("pandas")
    frame = mrtasim.run(baseline, allocators=["local", "auction"], replications=2,
                        set=SHORT).to_pandas()
    assert isinstance(frame, pandas.DataFrame)
    assert len(frame) == 4
    assert list(frame.columns[:3]) == ["replication", "seed", "allocator"]
    assert "completed_window" in frame.columns


def test_one_and_several_threads_agree(baseline):
    one = mrtasim.run(baseline, replications=2, jobs=1, set=SHORT).files()
    two = mrtasim.run(baseline, replications=2, jobs=2, set=SHORT).files()
    assert one == two


def test_sweep_resumes(baseline, tmp_path):
    out = tmp_path / "sweep"
    first = mrtasim.sweep(baseline, vary=["robots=4,6"], set={"cycles": 60, "warmup": 10,
                                                              "allocators": ["local"]},
                          replications=2, out=out)
    assert first["ran"] == 4 and first["completed"] and first["failures"] == []
    assert (out / "runs.csv").exists() and (out / "sweep.toml").exists()
    again = mrtasim.sweep(baseline, vary="robots=4,6", set={"cycles": 60, "warmup": 10,
                                                            "allocators": ["local"]},
                          replications=2, out=out)
    assert again["ran"] == 0 and again["already_done"] == 4


def test_plugins():
    plugins = {p["name"]: p for p in mrtasim.plugins() if "name" in p}
    assert {"local", "auction", "pauction", "central", "dqn"} <= set(plugins)
    assert "answer" in plugins["auction"]["capabilities"]
    names = [q["name"] for q in plugins["dqn"]["parameters"]]
    assert "learning_rate" in names
    assert mrtasim.search_path()


def test_the_readme_line(baseline):
    """The README's one line after the setup command."""
    code = ("import mrtasim; print(mrtasim.run(%r, replications=3).table())" % str(baseline))
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True,
                         text=True).stdout
    assert "30 replications" not in out and "3 replications" in out
    for name in ["local", "auction", "pauction", "central"]:
        assert name in out


def test_overrides_reach_the_scenario_unchanged():
    scenario = mrtasim.Scenario.from_toml('cycles = 30\nwarmup = 5\nallocators = ["local"]\n',
                                          set={"description": 'say "hi"\n\tand\\go'})
    assert scenario.description == 'say "hi"\n\tand\\go'
    assert mrtasim.Scenario.from_toml("cycles = 30\nwarmup = 5\n",
                                      set={"cycles": numpy.int64(40)}).cycles == 40
    assert mrtasim.Scenario.from_toml("cycles = 30\nwarmup = 5\n", set="cycles=50").cycles == 50


def test_arguments_of_the_wrong_type():
    with pytest.raises(TypeError):
        mrtasim.run(5)
    with pytest.raises(TypeError):
        mrtasim.run("x.toml", replications=2.0)


def test_allocators_as_one_string(baseline):
    result = mrtasim.run(baseline, allocators="local,central", set=SHORT)
    assert result.allocators == ["local", "central"]


def test_write_removes_a_stale_cycles_all(baseline, tmp_path):
    mrtasim.run(baseline, allocators=["local"], replications=2, set=SHORT).write(tmp_path)
    assert (tmp_path / "cycles_all.csv").exists()
    mrtasim.run(baseline, allocators=["local"], replications=1, set=SHORT).write(tmp_path)
    assert not (tmp_path / "cycles_all.csv").exists()


def test_to_pandas_without_runs_has_every_column(baseline):
    pytest.importorskip("pandas")
    import mrtasim as m
    result = mrtasim.run(baseline, allocators=["local"], set=SHORT)
    columns = ["replication", "seed", "allocator", *result.metric_names()]
    assert list(result.to_pandas().columns) == columns
    # runs.csv's columns: the extensions' metrics only when they are on.
    header = result.files()["runs.csv"].splitlines()[0].split(",")
    assert result.metric_names() == header[5:]
    assert set(result.metric_names()) < set(m._core.SUMMARY_METRICS)
    faulty = mrtasim.run(baseline, allocators=["local"], set={**SHORT, "faults.mtbf": 50})
    assert "lost" in faulty.metric_names() and "lost" not in result.metric_names()
    assert faulty.files()["runs.csv"].splitlines()[0].split(",")[5:] == faulty.metric_names()
    assert set(faulty.summary("local")) == set(faulty.metric_names())
