"""Overruns, and which of them were the machine's: the process off the CPU, or woken late,
and the catch-up after; the rest ran on the CPU past the deadline."""

from __future__ import annotations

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
