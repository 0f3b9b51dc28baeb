"""Errors are Python exceptions carrying file, line, column and key."""
import pytest

import mrtasim


def test_bad_key_names_file_line_column_and_key(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "bad"\ncycles = 0\n')
    with pytest.raises(mrtasim.BadInputError) as caught:
        mrtasim.Scenario.load(bad)
    error = caught.value
    assert isinstance(error, mrtasim.Error) and isinstance(error, ValueError)
    assert error.file == str(bad)
    assert (error.line, error.column, error.key) == (2, 10, "cycles")
    assert str(error).startswith(f"{bad}:2:10: cycles:")


def test_from_toml_syntax_error():
    with pytest.raises(mrtasim.BadInputError) as caught:
        mrtasim.Scenario.from_toml("cycles = = 3\n", name="text.toml")
    assert caught.value.file == "text.toml" and caught.value.line == 1


def test_bad_override(baseline):
    with pytest.raises(mrtasim.BadInputError) as caught:
        mrtasim.run(baseline, set={"robots": 0})
    assert caught.value.key == "robots"
    with pytest.raises(TypeError):
        mrtasim.run(baseline, set={"robots": object()})


def test_unknown_plugin(baseline):
    with pytest.raises(mrtasim.BadInputError, match="no_such"):
        mrtasim.run(baseline, allocators=["no_such"])


def test_missing_file(tmp_path):
    with pytest.raises(mrtasim.BadInputError):
        mrtasim.Scenario.load(tmp_path / "missing.toml")


def test_changed_scenario_value_is_checked(baseline):
    scenario = mrtasim.Scenario.load(baseline)
    scenario.warmup = scenario.cycles
    with pytest.raises(mrtasim.BadInputError) as caught:
        mrtasim.run(scenario)
    assert caught.value.key == "warmup"


def test_replications_out_of_range(baseline):
    with pytest.raises(mrtasim.BadInputError, match="replications"):
        mrtasim.run(baseline, replications=0)


def test_a_crashing_plugin_fails_its_own_runs(fixtures):
    crash = fixtures / "mrta_crash.so"
    scenario = mrtasim.Scenario.from_toml(
        'cycles = 40\nwarmup = 0\nrobots = 3\nallocators = ["local", "crash"]\n'
        f'[crash]\nplugin = "{crash}"\nhow = "segv"\ncycle = 5\n')
    result = mrtasim.run(scenario, replications=2)
    assert [f["allocator"] for f in result.failures] == ["crash", "crash"]
    assert "SIGSEGV" in result.failures[0]["message"]
    assert result.summary("local")["arrived"] > 0


def test_bad_sweep_grammar_names_the_option(baseline, tmp_path):
    with pytest.raises(mrtasim.BadInputError, match="robots"):
        mrtasim.sweep(baseline, vary=["robots"], out=tmp_path / "s")
    with pytest.raises(mrtasim.BadInputError):
        mrtasim.sweep(baseline, vary=["robots=7"], where="robots >", out=tmp_path / "s")
    assert not (tmp_path / "s").exists()  # refused before anything is written


def test_sweep_memory_limit(baseline, tmp_path):
    with pytest.raises(mrtasim.BadInputError, match="memory"):
        mrtasim.sweep(baseline, vary=["robots=7"], max_memory=1024, out=tmp_path / "s")
