"""Allocators written in Python: the same trace, the same host services and
the same refusals as the C++ plugins, and their failures as the allocator's
(docs/python.md, "Allocators in Python")."""
import os
import sys

import pytest

import mrtasim

from conftest import SOURCE

sys.path.insert(0, str(SOURCE / "examples" / "python"))
from auction import Auction  # noqa: E402
from local import Local  # noqa: E402

# Everything a run reports, but the allocator's name and the wall-clock
# decision times (not measured here: timing is off).
def metrics(summary):
    return {k: v for k, v in summary.items() if k != "allocator"}


@pytest.mark.parametrize("plugin,cls", [("local", Local), ("auction", Auction)])
def test_examples_give_the_plugins_exact_summaries(baseline, plugin, cls):
    # Under the plugin's name, the Python allocator draws the plugin's random
    # stream (auction breaks ties with it): every number must be the same.
    cpp = mrtasim.run(baseline, allocators=[plugin], replications=3, jobs=2)
    python = mrtasim.run(baseline, allocators=[(plugin, cls)], replications=3, jobs=2)
    assert not cpp.failures and not python.failures
    assert [metrics(s) for s in python.summaries()] == [metrics(s) for s in cpp.summaries()]
    for r in range(3):
        assert (python.cycles(plugin, r) == cpp.cycles(plugin, r)).all()
    assert python.summary(plugin)["completed"] > 0


def test_python_and_cpp_side_by_side_on_the_same_trace(baseline):
    result = mrtasim.run(baseline, allocators=["local", Local, "auction"], replications=2)
    assert result.allocators == ["local", "py_local", "auction"]
    for r in range(2):
        # local draws no random number, so its name does not matter.
        assert metrics(result.summary("py_local", r)) == metrics(result.summary("local", r))
    table = result.table()
    assert "py_local" in table and "auction" in table


def test_results_do_not_depend_on_threads(baseline):
    class Coin(mrtasim.Allocator):
        """runs a fitting task when a coin from the allocator's stream says so"""

        def robot_turn(self, turn):
            for task in turn.pending():
                if turn.fits(task) and turn.random_unit() < 0.7:
                    turn.run(task)

    one = mrtasim.run(baseline, allocators=[Coin], replications=4, jobs=1)
    two = mrtasim.run(baseline, allocators=[Coin], replications=4, jobs=2)
    assert one.summaries() == two.summaries()
    # Tasks left undecided are postponed by the host, as for a plugin.
    assert one.summary("Coin")["completed"] > 0


class Impossible(mrtasim.Allocator):
    """The impossible fixture (tests/fixtures/impossible.cpp) in Python, but
    for its requests on an unknown task id: refused requests, then local."""

    name = "impossible"
    empty_turns = 0  # turns with an empty queue, counted over the run

    def robot_turn(self, turn):
        pending = turn.pending()
        if not pending:
            Impossible.empty_turns += 1
        else:
            first = pending[0]
            expect(turn.assign(first, turn.robot), mrtasim.E_NOT_ALLOWED)
            expect(turn.enqueue(first, turn.robot), mrtasim.E_NOT_ALLOWED)
            expect(turn.award(first, 0), mrtasim.E_NO_OFFER)
            turn.offer(first)
            expect(turn.last_offer_status, mrtasim.OK)
            expect(turn.award(first, -5), mrtasim.E_OUT_OF_RANGE)
        assert turn.area_robots() == []
        for task in pending:
            if not turn.fits(task):
                expect(turn.run(task), mrtasim.E_NO_FIT)
                break
        for task in turn.pending():
            if turn.fits(task):
                expect(turn.run(task), mrtasim.OK)
                turn.offer(task)
                expect(turn.last_offer_status, mrtasim.E_NOT_PENDING)
            else:
                turn.postpone(task)


def expect(got, want):
    if got != want:
        raise AssertionError(f"the host returned {got}, expected {want}")


def test_refused_actions_are_counted_as_for_a_plugin(baseline, fixtures):
    over = {"cycles": 120, "warmup": 20}
    python = mrtasim.run(baseline, allocators=[Impossible], replications=1, set=over)
    assert not python.failures, python.failures
    cpp_scenario = mrtasim.Scenario.from_toml(
        (baseline.read_text()
         + f'\n[impossible]\nplugin = "{fixtures / "mrta_impossible.so"}"\n'),
        set={**over, "allocators": ["impossible", "local"]})
    cpp = mrtasim.run(cpp_scenario, replications=1)
    assert not cpp.failures, cpp.failures
    got = python.diagnostics("impossible")["refused"]
    want = cpp.diagnostics("impossible")["refused"]
    # The C++ fixture makes four more refused requests in every robot turn,
    # on an unknown id: postpone, run and offer (NOT_PENDING), award (NO_OFFER);
    # and it asks to assign and enqueue an unknown id when the queue is empty.
    turns = 120 * 7
    assert 0 < Impossible.empty_turns < turns
    assert got["MRTA_E_NOT_PENDING"] == want["MRTA_E_NOT_PENDING"] - 3 * turns
    assert got["MRTA_E_NO_OFFER"] == want["MRTA_E_NO_OFFER"] - turns
    assert got["MRTA_E_NOT_ALLOWED"] == want["MRTA_E_NOT_ALLOWED"] - 2 * Impossible.empty_turns
    for status in ("MRTA_E_NO_FIT", "MRTA_E_OUT_OF_RANGE"):
        assert got[status] == want[status] > 0
    # Otherwise both behave as local: the same tasks run and fail.
    outcomes = ("arrived", "completed", "failed", "completed_window", "failed_window",
                "cpu_payload", "mem_payload", "pending_at_end")
    for key in outcomes:
        assert python.summary("impossible")[key] == cpp.summary("local")[key], key
    assert python.diagnostics("impossible")["first_refusal"]["cycle"] == 0


class Broken(mrtasim.Allocator):
    """fails at cycle 5"""

    def robot_turn(self, turn):
        if turn.now == 5:
            self.fail(turn)
        for task in turn.pending():
            turn.postpone(task)

    def fail(self, turn):
        raise ValueError(f"no decision for robot {turn.robot}")


def test_an_exception_is_the_allocators_error_with_its_traceback(baseline):
    result = mrtasim.run(baseline, allocators=["local", Broken], replications=2)
    assert {f["allocator"] for f in result.failures} == {"Broken"}
    assert len(result.failures) == 2
    message = result.failures[0]["message"]
    assert "at cycle 5" in message
    assert "Traceback (most recent call last)" in message
    assert "in fail" in message and os.path.basename(__file__) in message
    assert "ValueError: no decision for robot" in message
    # The other allocator's runs are whole.
    assert len(result.summaries()) == 2
    assert {s["allocator"] for s in result.summaries()} == {"local"}


def test_an_exception_in_the_constructor_is_bad_input(baseline):
    class Refuses(mrtasim.Allocator):
        def __init__(self, info, **params):
            raise RuntimeError(f"cannot run with {info.n_robots} robots")

        def robot_turn(self, turn):
            pass

    with pytest.raises(mrtasim.BadInputError) as caught:
        mrtasim.run(baseline, allocators=[Refuses], replications=1)
    assert "create failed" in str(caught.value)
    assert "RuntimeError: cannot run with 7 robots" in str(caught.value)


class Threshold(mrtasim.Allocator):
    """runs tasks up to a load"""

    parameters = {"limit": 0.8, "verbose": False, "label": "x", "spare": 3}

    def __init__(self, info, limit, verbose, label, spare):
        super().__init__(info)
        self.limit, self.label, self.spare = limit, label, spare
        assert isinstance(verbose, bool) and isinstance(spare, int)

    def robot_turn(self, turn):
        state = turn.state()
        for task in turn.pending():
            used = state.cpu_running + state.cpu_reserved + task.cpu
            if turn.fits(task) and used <= self.limit * state.cpu_capacity:
                turn.run(task)
                state = turn.state()


def test_parameters_reach_the_constructor_and_are_checked(baseline):
    low = mrtasim.run(baseline, allocators=[("low", Threshold, {"limit": 0.3, "spare": 1})],
                      replications=1)
    high = mrtasim.run(baseline, allocators=[("high", Threshold, {"limit": 1})], replications=1)
    assert low.summary("low")["cpu_payload"] < high.summary("high")["cpu_payload"]
    with pytest.raises(mrtasim.BadInputError, match=r"low\.speed: unknown parameter"):
        mrtasim.run(baseline, allocators=[("low", Threshold, {"speed": 1})], replications=1)
    with pytest.raises(mrtasim.BadInputError, match=r"low\.verbose: expected a boolean"):
        mrtasim.run(baseline, allocators=[("low", Threshold, {"verbose": 1})], replications=1)


def test_a_turn_kept_past_its_call_fails_the_run(baseline):
    class Keeps(mrtasim.Allocator):
        kept = None

        def robot_turn(self, turn):
            if self.kept is not None:
                self.kept.pending()
            self.kept = turn

    result = mrtasim.run(baseline, allocators=[Keeps], replications=1)
    assert "belongs to a call that has returned" in result.failures[0]["message"]


def test_answers_and_events(baseline):
    class Accepting(mrtasim.Allocator):
        """offers what does not fit; accepts what fits; counts events"""

        name = "accepting"

        def __init__(self, info):
            super().__init__(info)
            self.events = {}
            self.cycles = 0

        def robot_turn(self, turn):
            for task in turn.pending():
                if turn.fits(task):
                    turn.run(task)
                elif not task.transferred:
                    answers = turn.offer(task)
                    takers = [a.robot for a in answers if a.kind == mrtasim.Answer.ACCEPT]
                    if takers:
                        expect(turn.award(task, takers[0]), mrtasim.OK)

        def answer(self, turn, task, from_robot):
            assert from_robot != turn.robot
            return turn.fits(task)  # True: accept, False: decline

        def on_event(self, event):
            self.events[event.kind] = self.events.get(event.kind, 0) + 1
            if event.kind == mrtasim.EVENT_TRANSFERRED and event.time >= self.info.warmup:
                self.events["window_transfers"] = self.events.get("window_transfers", 0) + 1

        def end_cycle(self, time):
            self.cycles += 1
            if time == 799:
                assert self.cycles == 800
                # The host's own counts, as the events told them.
                Accepting.seen = dict(self.events)

    result = mrtasim.run(baseline, allocators=[Accepting], replications=1, jobs=1)
    summary = result.summary("accepting")
    assert summary["transfers_succeeded"] > 0
    assert Accepting.seen[mrtasim.EVENT_COMPLETED] == summary["completed"]
    # transfers_succeeded counts the measurement window (docs/results.md).
    assert Accepting.seen["window_transfers"] == summary["transfers_succeeded"]
    assert Accepting.seen[mrtasim.EVENT_TRANSFERRED] > summary["transfers_succeeded"]
    assert Accepting.seen[mrtasim.EVENT_FAILED] == summary["failed"]


def test_a_bad_answer_fails_the_run(baseline):
    class Garbled(mrtasim.Allocator):
        def robot_turn(self, turn):
            for task in turn.pending():
                if not task.transferred:
                    turn.offer(task)

        def answer(self, turn, task, from_robot):
            return "yes"

    result = mrtasim.run(baseline, allocators=[Garbled], replications=1)
    assert "answer() must return" in result.failures[0]["message"]


def test_bad_allocator_arguments_are_type_errors(baseline):
    class NoTurn:
        pass

    with pytest.raises(TypeError, match="robot_turn"):
        mrtasim.run(baseline, allocators=[NoTurn], replications=1)
    with pytest.raises(TypeError):
        mrtasim.run(baseline, allocators=[Local()], replications=1)
    with pytest.raises(ValueError, match="given twice"):
        mrtasim.run(baseline, allocators=[Local, ("py_local", Local)], replications=1)


def test_a_table_of_the_scenario_gives_a_python_allocator_its_parameters(baseline, tmp_path):
    scenario = tmp_path / "low.toml"
    scenario.write_text(baseline.read_text() + "\n[low]\nlimit = 0.3\n")
    seen = []

    class Spy(Threshold):
        def __init__(self, info, **parameters):
            super().__init__(info, **parameters)
            seen.append((parameters["limit"], parameters["spare"]))

    mrtasim.run(scenario, allocators=[("low", Spy)], replications=1, set={"low.spare": 7})
    mrtasim.run(scenario, allocators=[("low", Spy, {"limit": 0.5})], replications=1)
    # The probe and the run each make one instance.
    assert seen == [(0.3, 7), (0.3, 7), (0.5, 3), (0.5, 3)]
    # A table that names another plugin is no Python allocator's.
    scenario.write_text(baseline.read_text() + '\n[low]\nplugin = "local"\n')
    with pytest.raises(mrtasim.BadInputError, match="names the plugin 'local'") as caught:
        mrtasim.run(scenario, allocators=[("low", Spy)], replications=1)
    assert caught.value.line is None or "low.toml" in str(caught.value)


def test_a_python_coordinator_and_its_state(baseline, tmp_path):
    class Round(mrtasim.Allocator):
        """centralised: the area's pool goes round robin to the robots that fit"""

        name = "round"

        def __init__(self, info):
            super().__init__(info)
            self.placed = 0

        def robot_turn(self, turn):
            assert turn.pending() == [] or all(t.postponements > 0 for t in turn.pending())

        def coordinator_turn(self, turn):
            assert turn.robot == -1
            robots = turn.area_robots()
            for task in turn.pending():
                for robot in robots:
                    if turn.fits(task, robot):
                        expect(turn.assign(task, robot), mrtasim.OK)
                        self.placed += 1
                        break
                else:
                    if robots:
                        expect(turn.enqueue(task, robots[task.id % len(robots)]), mrtasim.OK)

        def save_state(self, path):
            with open(path, "w") as file:
                file.write(str(self.placed))

        def load_state(self, path):
            with open(path) as file:
                self.loaded = int(file.read())

    saved = tmp_path / "round.txt"
    result = mrtasim.run(baseline, allocators=[("round", Round)], replications=1)
    assert not result.failures, result.failures
    summary = result.summary("round")
    # Assigned tasks run at once, with no transfer and no overhead (model 6.4).
    assert summary["completed"] > 0 and summary["transfers_succeeded"] == 0
    assert summary["cpu_overhead"] == 0
    scenario = tmp_path / "round.toml"
    scenario.write_text(baseline.read_text() + f'\n[round]\nsave = "{saved}"\n')
    mrtasim.run(scenario, allocators=[("round", Round)], replications=1)
    assert int(saved.read_text()) > 0
    scenario.write_text(baseline.read_text() + f'\n[round]\nload = "{saved}"\n')
    assert not mrtasim.run(scenario, allocators=[("round", Round)], replications=1).failures
