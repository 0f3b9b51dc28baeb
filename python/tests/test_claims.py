"""mrtasim.claims: the claims of a claims file judged by the engine of
`mrtasim claims` (docs/claims.md), its outcome as a dict."""
import json
import os
import subprocess

import pytest

import mrtasim
from conftest import interrupted

# The claims file's scenario: three replications of 120 cycles of local and
# auction on the baseline.
SET = '["cycles=120", "warmup=40", "allocators=[\\"local\\", \\"auction\\"]"]'
HOLDS = "transfers_succeeded[auction] > transfers_succeeded[local]"
# completed_window[auction] - completed_window[auction] is 0 in every
# replication: a division by zero, so the claim is invalid.
BY_ZERO = "completed_window[local] / (completed_window[auction] - completed_window[auction]) > 1"


def claims_file(folder, baseline, second=BY_ZERO, second_id="by-zero"):
    """A claims file of two claims; the second claim's expression is on line
    16, from column 9."""
    path = folder / "small.toml"
    path.write_text(f"""[study]
name = "small"
replications = 3

[scenarios.base]
file = {json.dumps(str(baseline))}
set = {SET}

[[claim]]
id = "auction-transfers"
text = "auction transfers more than local"
expr = "{HOLDS}"

[[claim]]
id = "{second_id}"
expr = "{second}"
""")
    return path


def test_the_file_layout(tmp_path, baseline):
    lines = claims_file(tmp_path, baseline).read_text().splitlines()
    assert lines[15] == f'expr = "{BY_ZERO}"'


def test_verdicts_and_fields(tmp_path, baseline):
    outcome = mrtasim.claims(claims_file(tmp_path, baseline), out=tmp_path / "res", jobs=2)
    assert outcome["out"] == str(tmp_path / "res")
    assert outcome["keys"] == [] and len(outcome["readings"]) == 1
    assert outcome["completed"] and outcome["stopped_by"] is None
    assert outcome["failures"] == [] and outcome["missing"] == 0
    # Three runs (a sweep's run is one replication of every allocator), all
    # made by this call.
    assert (outcome["to_run"], outcome["reused"]) == (3, 0)
    reading = outcome["readings"][0]
    assert reading["values"] == [] and reading["changes"] == 0
    holds, invalid = reading["claims"]
    assert holds["id"] == "auction-transfers" and holds["verdict"] == "holds"
    assert holds["text"] == "auction transfers more than local"
    assert holds["n"] == 3
    assert holds["comparison"] == HOLDS and holds["relation"] == ">"
    assert holds["threshold"] == 0.0
    # It holds: the interval lies above the threshold (docs/claims.md, "Verdicts").
    assert holds["ci_low"] > holds["threshold"]
    assert holds["ci_low"] <= holds["estimate"] <= holds["ci_high"]
    assert 0 <= holds["p_value"] <= 1 - holds["level"]
    assert 0.95 <= holds["level"] < 1
    assert holds["replications_needed"] is None and holds["note"] == ""
    assert invalid["id"] == "by-zero" and invalid["verdict"] == "invalid"
    assert "zero" in invalid["note"]
    for key in ["estimate", "ci_low", "ci_high", "threshold", "p_value",
                "replications_needed"]:
        assert invalid[key] is None, key
    assert outcome["nearest_reading"] is None  # not every claim holds
    # The values are those of claims.csv.
    rows = (tmp_path / "res" / "claims.csv").read_text().splitlines()
    assert rows[1].startswith("0,auction-transfers,holds,3,")
    assert rows[2].startswith("0,by-zero,invalid,")
    assert (tmp_path / "res" / "base" / "runs.csv").exists()


def test_claims_csv_is_the_tools(tmp_path, baseline):
    path = claims_file(tmp_path, baseline)
    mrtasim.claims(path, out=tmp_path / "py", jobs=2)
    tool = os.environ.get("MRTASIM_TOOL")
    if not tool:
        pytest.skip("MRTASIM_TOOL is not set")
    done = subprocess.run([tool, "claims", str(path), "--out", str(tmp_path / "tool"), "--jobs",
                           "2", "--quiet"], capture_output=True, text=True)
    assert done.returncode == 1, done.stderr  # an invalid claim: exit 1 (docs/claims.md)
    for name in ["claims.csv", "claims.toml", "base/runs.csv"]:
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "tool" / name).read_bytes(), \
            name


def test_a_second_call_reuses_the_runs(tmp_path, baseline):
    path = claims_file(tmp_path, baseline)
    first = mrtasim.claims(path, out=tmp_path / "res")
    runs = sorted((tmp_path / "res" / "base").rglob("*.run"))
    assert len(runs) == 3
    times = [p.stat().st_mtime_ns for p in runs]
    again = mrtasim.claims(path, out=tmp_path / "res")
    assert (again["to_run"], again["reused"]) == (0, 3)
    assert again["readings"] == first["readings"]
    assert [p.stat().st_mtime_ns for p in runs] == times
    # More replications reuse those done and make only the new ones.
    more = mrtasim.claims(path, out=tmp_path / "res", replications=4)
    assert (more["to_run"], more["reused"]) == (1, 3)
    assert more["readings"][0]["claims"][0]["n"] == 4


def test_a_damaged_run_is_made_again_with_a_warning(tmp_path, baseline):
    path = claims_file(tmp_path, baseline)
    first = mrtasim.claims(path, out=tmp_path / "res")
    damaged = sorted((tmp_path / "res" / "base").rglob("*-r1.run"))[0]
    damaged.write_bytes(damaged.read_bytes()[:10])
    with pytest.warns(RuntimeWarning, match="scenario base: .*damaged"):
        again = mrtasim.claims(path, out=tmp_path / "res")
    assert (again["to_run"], again["reused"]) == (1, 2)
    assert len(again["warnings"]) == 1 and again["warnings"][0].startswith("scenario base: ")
    assert again["readings"] == first["readings"]


def test_vary_gives_one_reading_per_point(tmp_path, baseline):
    outcome = mrtasim.claims(claims_file(tmp_path, baseline, second="failed_1[local] >= 0",
                                         second_id="failed-1"),
                             vary="robots=7,5", replications=2, out=tmp_path / "res", jobs=2)
    assert outcome["keys"] == ["robots"]
    assert [r["values"] for r in outcome["readings"]] == [["7"], ["5"]]
    assert [r["changes"] for r in outcome["readings"]] == [0, 1]
    verdicts = [[c["verdict"] for c in r["claims"]] for r in outcome["readings"]]
    needed = [[c["replications_needed"] for c in r["claims"]] for r in outcome["readings"]]
    # With 7 robots both claims hold on 2 replications; with 5 the spread
    # is wider and neither is decided: a 3rd and a 4th replication would
    # likely decide them (as claims.csv and sensitivity.csv say).
    assert verdicts == [["holds", "holds"], ["undecided", "undecided"]]
    assert needed == [[None, None], [3, 4]]
    for reading in outcome["readings"]:
        assert [c["id"] for c in reading["claims"]] == ["auction-transfers", "failed-1"]
        assert [c["n"] for c in reading["claims"]] == [2, 2]
    assert outcome["nearest_reading"] == 0
    res = tmp_path / "res"
    assert (res / "sensitivity.csv").read_text().splitlines()[1].startswith(
        "auction-transfers,holds,1,0,1,0,robots=5: undecided,")
    assert (res / "readings.csv").read_text().splitlines()[1:] == ["0,7,0,2,0,0,0",
                                                                    "1,5,1,0,0,2,0"]
    rows = (res / "claims.csv").read_text().splitlines()
    assert rows[0].startswith("point,robots,claim,verdict,")
    assert rows[4].startswith("1,5,failed-1,undecided,2,")
    # A reading without vary into the same folder leaves no stale sensitivity.
    mrtasim.claims(claims_file(tmp_path, baseline, second="failed_1[local] >= 0",
                               second_id="failed-1"), replications=2, out=res)
    assert not (res / "sensitivity.csv").exists()


def test_a_bad_expression_names_its_line_and_column(tmp_path, baseline):
    path = claims_file(tmp_path, baseline, second="completed_windw[auction] > 0")
    with pytest.raises(mrtasim.BadInputError) as caught:
        mrtasim.claims(path, out=tmp_path / "res")
    error = caught.value
    assert (error.file, error.line, error.column, error.key) == (str(path), 16, 9, "claim.expr")
    assert "completed_windw" in str(error) and "completed_window" in str(error)
    assert str(error).startswith(f"{path}:16:9: claim.expr:")
    assert not (tmp_path / "res").exists()  # refused before anything ran


def test_an_unknown_allocator_is_refused_before_anything_runs(tmp_path, baseline):
    path = claims_file(tmp_path, baseline, second="completed_window[central] > 0")
    with pytest.raises(mrtasim.BadInputError, match="central") as caught:
        mrtasim.claims(path, out=tmp_path / "res")
    assert (caught.value.line, caught.value.column) == (16, 26)
    assert not (tmp_path / "res").exists()


def test_arguments_of_the_wrong_type(tmp_path):
    with pytest.raises(TypeError):
        mrtasim.claims(tmp_path / "x.toml", replications=2.0)
    with pytest.raises(TypeError):
        mrtasim.claims(tmp_path / "x.toml", max_memory="1G")


def test_replications_below_one_are_refused(tmp_path, baseline):
    with pytest.raises(mrtasim.BadInputError, match="replications") as caught:
        mrtasim.claims(claims_file(tmp_path, baseline), replications=0, out=tmp_path / "res")
    assert caught.value.key == "replications"
    assert not (tmp_path / "res").exists()


def test_a_missing_file(tmp_path):
    with pytest.raises(mrtasim.BadInputError):
        mrtasim.claims(tmp_path / "missing.toml", out=tmp_path / "res")


def test_progress_names_each_scenario(tmp_path, baseline, capfd):
    mrtasim.claims(claims_file(tmp_path, baseline), out=tmp_path / "res", progress=True)
    err = capfd.readouterr().err
    assert "mrtasim: scenario base: 3 runs to make, 0 reused\n" in err
    assert err.endswith("mrtasim: 3/3 runs\n")


CTRL_C = """
import sys, mrtasim
print("started", flush=True)
try:
    mrtasim.claims(sys.argv[1], out=sys.argv[2], jobs=1)
except KeyboardInterrupt:
    print("interrupted", flush=True)
    sys.exit(7)
print("finished", flush=True)
"""


def test_ctrl_c_stops_the_study(tmp_path, baseline):
    # One replication far too long to finish while the test waits (as in
    # test_cancel.py): only a cancel ends it.
    path = tmp_path / "long.toml"
    path.write_text(f"""[study]
replications = 1
[scenarios.base]
file = {json.dumps(str(baseline))}
set = ["cycles=2000000", "allocators=[\\"local\\", \\"auction\\"]"]
[[claim]]
expr = "{HOLDS}"
id = "c"
""")
    status, out, err = interrupted(CTRL_C, path, tmp_path / "res")
    assert status == 7, err
    assert "interrupted" in out
    assert not (tmp_path / "res" / "claims.csv").exists()  # nothing judged
