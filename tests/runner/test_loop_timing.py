"""Overruns, and which of them were the machine's: the process off the CPU, or woken late,
and the catch-up after; the rest ran on the CPU past the deadline."""

from __future__ import annotations

import pytest

from bench.clock import SimClock
from bench.runner.loop_timing import LoopTimer

PERIOD = 0.001


class _Machine:
    """A simulated clock and a thread CPU clock that runs only while the process does."""

    def __init__(self) -> None:
        self.clock = SimClock()
        self.cpu_s = 0.0

    def work(self, seconds: float) -> None:
        self.clock.sleep_until(self.clock.now() + seconds)
        self.cpu_s += seconds

    def stall(self, seconds: float) -> None:
        self.clock.sleep_until(self.clock.now() + seconds)


def _timer(machine: _Machine, cycles: int) -> LoopTimer:
    return LoopTimer(machine.clock, PERIOD, cycles, cpu_time=lambda: machine.cpu_s)


def test_work_that_does_not_fit_is_not_put_down_to_the_machine() -> None:
    machine = _Machine()
    timer = _timer(machine, 10)
    timer.wait(0)
    machine.work(1.4 * PERIOD)
    assert timer.finish(0)
    timer.wait(1)  # at once, 0.4 periods late: the catch-up of the loop's own overrun
    machine.work(0.7 * PERIOD)
    assert timer.finish(1)
    timer.wait(2)
    machine.work(0.2 * PERIOD)
    assert not timer.finish(2)
    assert (timer.overruns, timer.overruns_machine) == (2, 0)
    stats = timer.stats()
    assert (stats.overruns, stats.overruns_machine) == (2, 0)
    assert stats.to_dict()["overruns_machine"] == 0


def test_a_stall_inside_a_cycle_and_its_catch_up_are_the_machines() -> None:
    machine = _Machine()
    timer = _timer(machine, 10)
    timer.wait(0)
    machine.work(0.3 * PERIOD)
    machine.stall(3.0 * PERIOD)  # descheduled mid-cycle: it ends at 3.3 periods
    assert timer.finish(0)
    for k in (1, 2, 3):  # catching up: late starts, each still overrunning
        timer.wait(k)
        machine.work(0.3 * PERIOD)
        assert timer.finish(k)
    timer.wait(4)  # started at 4.2, done at 4.5: caught up
    machine.work(0.3 * PERIOD)
    assert not timer.finish(4)
    assert (timer.overruns, timer.overruns_machine) == (4, 4)


def test_a_late_wake_up_is_the_machines_and_a_fresh_chain_is_judged_anew() -> None:
    machine = _Machine()
    timer = _timer(machine, 10)
    timer.wait(0)
    machine.work(0.2 * PERIOD)
    assert not timer.finish(0)
    machine.stall(1.5 * PERIOD)  # asleep past deadline 1: woken 0.7 periods late
    timer.wait(1)
    machine.work(0.5 * PERIOD)
    assert timer.finish(1)
    timer.wait(2)
    machine.work(0.2 * PERIOD)
    assert not timer.finish(2)
    timer.wait(3)  # on time; this one's own work overruns: the loop's
    machine.work(1.2 * PERIOD)
    assert timer.finish(3)
    assert (timer.overruns, timer.overruns_machine) == (2, 1)


def test_execution_time_is_the_cycles_own_work_and_its_load_the_share_of_the_period() -> None:
    machine = _Machine()
    timer = LoopTimer(
        machine.clock, PERIOD, 10, cpu_time=lambda: machine.cpu_s, work_clock=machine.clock.now
    )
    works = (0.3, 0.5, 1.4, 0.2)
    for k, work in enumerate(works):
        timer.wait(k)
        machine.work(work * PERIOD)
        assert timer.work_done() == pytest.approx(work * PERIOD)
        machine.stall(0.05 * PERIOD)  # the slack's work: not the cycle's execution time
        timer.finish(k)
    stats = timer.stats()
    recorded = [value / (PERIOD * 1e6) for value in timer.execution_us()]
    assert recorded == pytest.approx(list(works))
    assert stats.execution_us.max == pytest.approx(1.4 * PERIOD * 1e6)
    assert stats.execution_cpu_us.max == pytest.approx(1.4 * PERIOD * 1e6)
    assert stats.load_p50 == pytest.approx(stats.execution_us.p50 / (PERIOD * 1e6))
    assert stats.load_p99 > 1.0  # the 1.4-period cycle
    assert timer.overruns == 1  # only the cycle whose work ran past the next deadline
    # the cycle after it started late by what its work took beyond the period (and the slack)
    assert stats.max_us == pytest.approx((1.4 + 0.05 - 1.0) * PERIOD * 1e6)
    # a window leaves out the first cycles
    assert timer.stats(skip=3).execution_us.p50 == pytest.approx(0.2 * PERIOD * 1e6)


def test_a_stall_counts_in_the_wall_execution_time_but_not_in_the_cpu_one() -> None:
    machine = _Machine()
    timer = LoopTimer(
        machine.clock, PERIOD, 4, cpu_time=lambda: machine.cpu_s, work_clock=machine.clock.now
    )
    timer.wait(0)
    machine.work(0.2 * PERIOD)
    machine.stall(0.6 * PERIOD)  # another process had the CPU
    timer.work_done()
    timer.finish(0)
    stats = timer.stats()
    assert stats.execution_us.p50 == pytest.approx(0.8 * PERIOD * 1e6)
    assert stats.execution_cpu_us.p50 == pytest.approx(0.2 * PERIOD * 1e6)


def test_a_timer_without_a_cpu_clock_reads_none_and_blames_nothing_on_the_machine() -> None:
    machine = _Machine()
    reads = 0

    def wall() -> float:
        nonlocal reads
        reads += 1
        return machine.clock.now()

    timer = LoopTimer(machine.clock, PERIOD, 4, cpu_time=None, work_clock=wall)
    for k in range(3):
        timer.wait(k)
        machine.stall(3.0 * PERIOD if k == 0 else 0.2 * PERIOD)
        timer.work_done()
        timer.finish(k)
    assert reads == 6  # the wall clock only, at each wake-up and end of work
    stats = timer.stats()
    assert stats.execution_cpu_us is None and "execution_cpu_us" not in stats.to_dict()
    assert stats.execution_us.max == pytest.approx(3.0 * PERIOD * 1e6)
    assert (timer.overruns, timer.overruns_machine) == (3, 0)  # the stall and its catch-up
