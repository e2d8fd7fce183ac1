"""In real time the loop's thread gets a CPU of its own and what the run starts the others
(``bench.runner.cpu_split``): real affinity calls, in a thread of the test's own so the
rest of the suite keeps its CPUs."""

from __future__ import annotations

import os
import subprocess
import sys
import threading
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

import pytest
from msgspec.structs import replace

from bench.errors import ScenarioError
from bench.run_description import describe
from bench.runner.cpu_split import CpuSplit, allowed_cpus
from bench.runner.run import RunOptions, loop_spins, run_scenario
from bench.scenario.loader import load_scenario
from bench.scenario.model import OverloadAction, RunMode

CPUS = allowed_cpus()
pytestmark = pytest.mark.skipif(
    CPUS is None or len(CPUS) < 2, reason="needs CPU affinity and two CPUs or more"
)
T = TypeVar("T")


def _in_a_thread(work: Callable[[], T]) -> T:
    """``work()`` in a thread of its own (affinity is per thread), its result or its error."""
    results: list[T] = []
    errors: list[BaseException] = []

    def run() -> None:
        try:
            results.append(work())
        except BaseException as error:  # handed to the test's thread
            errors.append(error)

    thread = threading.Thread(target=run)
    thread.start()
    thread.join()
    if errors:
        raise errors[0]
    return results[0]


def test_the_loop_takes_the_lowest_cpu_or_the_one_named_and_the_rest_get_the_others() -> None:
    assert CPUS is not None
    split = CpuSplit.choose(None)
    assert split is not None
    assert split.loop == min(CPUS) and split.others == CPUS - {min(CPUS)}
    named = CpuSplit.choose(max(CPUS))
    assert named is not None and named.loop == max(CPUS)


def test_a_process_started_on_the_helpers_side_runs_off_the_loops_cpu() -> None:
    split = CpuSplit.choose(None)
    assert split is not None
    script = "import os; print(sorted(os.sched_getaffinity(0)))"

    def work() -> tuple[set[int], str, set[int], set[int], set[int], set[int]]:
        before = set(os.sched_getaffinity(0))
        with split.helpers_side():
            seen_here = set(os.sched_getaffinity(0))
            child = subprocess.run(
                [sys.executable, "-c", script], capture_output=True, text=True, check=True
            ).stdout
            with split.loop_side():
                on_loop = set(os.sched_getaffinity(0))
            back_here = set(os.sched_getaffinity(0))
        return seen_here, child, on_loop, back_here, before, set(os.sched_getaffinity(0))

    seen_here, child, on_loop, back_here, before, after = _in_a_thread(work)
    assert seen_here == split.others
    assert child.strip() == str(sorted(split.others))  # inherited by what the run starts
    assert on_loop == {split.loop}
    assert back_here == split.others  # each side gives back the CPUs it was entered with
    assert after == before  # the thread has its CPUs back


def test_a_real_time_run_says_where_its_loop_ran(tmp_path: Path) -> None:
    base = load_scenario("triplex_pitch_sas")
    rates = replace(base.rates, plant_hz=200.0, ahrs_hz=100.0, fcc_hz=100.0)
    scenario = replace(base, rates=rates, compare_without_sas=False)
    options = RunOptions(
        mode=RunMode.REALTIME,
        duration_s=0.5,
        out=tmp_path / "run",
        zenoh=False,
        mavlink=False,
        mcap=False,
        report=False,
        warm_up=False,
        force=True,
        on_overload=OverloadAction.CONTINUE,
    )
    summary = _in_a_thread(lambda: run_scenario(scenario, options).summary)
    assert CPUS is not None
    assert summary["timing"]["cpus"] == {"loop": min(CPUS), "others": sorted(CPUS - {min(CPUS)})}
    assert summary["timing"]["busy_wait"] is False  # it sleeps between cycles unless asked
    # asked to, on a CPU of its own it spins between cycles: its CPU time is its wall time
    spinning = replace(scenario, timing=replace(scenario.timing, busy_wait=True))
    options = replace(options, out=tmp_path / "spinning")
    summary = _in_a_thread(lambda: run_scenario(spinning, options).summary)
    assert summary["timing"]["busy_wait"] is True
    assert summary["cpu_time_s"] >= 0.9 * summary["wall_time_s"]
    unpinned = replace(spinning, timing=replace(spinning.timing, pin_loop=False))
    options = replace(options, out=tmp_path / "unpinned")
    timing = _in_a_thread(lambda: run_scenario(unpinned, options).summary)["timing"]
    assert "cpus" not in timing and timing["busy_wait"] is False


def test_a_loop_cpu_the_process_may_not_use_is_refused_naming_the_key() -> None:
    assert CPUS is not None
    base = load_scenario("triplex_pitch_sas")
    wrong = replace(base, timing=replace(base.timing, loop_cpu=max(CPUS) + 1000))
    with pytest.raises(ScenarioError, match=r"timing\.loop_cpu.*CPU \d+: this process may use"):
        describe(wrong)


def test_the_description_says_which_buses_may_start_threads() -> None:
    """The run builds its rig on the loop's CPU unless its buses may start threads (zenoh's
    sessions, any interface not known to start none): those threads belong on the other CPUs."""
    base = load_scenario("triplex_pitch_sas")
    for interface, starts_threads in (
        ("inprocess", False),
        ("virtual", False),
        ("udp_multicast", False),
        ("zenoh", True),
        ("socketcand", True),  # a plugin the bench does not know: assumed to start some
    ):
        scenario = replace(base, can=replace(base.can, interface=interface))
        scenario = replace(scenario, timing=replace(scenario.timing, busy_wait=True))
        description = describe(scenario, mode=RunMode.REALTIME)
        assert description.opens_threads is starts_threads, interface
        # a loop that spins holds the interpreter's lock: not beside threads that need it
        split = CpuSplit(loop=min(CPUS or {0}), others=frozenset({1}))
        assert loop_spins(description, split) is not starts_threads, interface
        assert not loop_spins(description, None)  # no CPU of its own: it sleeps
        quiet = replace(scenario, timing=replace(scenario.timing, busy_wait=False))
        assert not loop_spins(describe(quiet, mode=RunMode.REALTIME), split)
    assert (
        not describe(replace(base, can=replace(base.can, interface="zenoh")))
        .in_process()
        .opens_threads
    )
