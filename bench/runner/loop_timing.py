"""Drift-free periodic loop timing: absolute deadlines, lateness and overrun accounting.

Deadline ``k`` is ``k * period`` from the loop start, never "previous wake + period", so one
late cycle is followed by on-time ones instead of shifting the whole schedule. A cycle that
finishes after the next deadline is an overrun; the loop runs the next cycle at once and
catches up, which keeps simulated time locked to wall time.

Each overrun is also sorted by what kept the cycle from its deadline. It is the machine's
when the process was off the CPU for at least half a period of the cycle (wall time minus
the thread's CPU time, which leaves out time stolen by the hypervisor), or when the cycle
was woken half a period late without a late cycle before it, and so is every overrun that
follows one of the machine's in the same run of overruns (the catch-up). The others ran on
the CPU past the deadline: too much work in the cycle, or a CPU slowed down (on a shared
host, by its neighbours' use of caches and memory); timing alone cannot tell those apart.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import msgspec
import numpy as np

from bench.clock import Clock
from links.percentiles import p50_p99_max

IDLE_MARGIN_S = 0.0005
"""An idle task hands the wait back this long before the deadline (the clock's spin)."""


class Percentiles(msgspec.Struct, frozen=True):
    """p50, p99 and max of a series of per-cycle figures (microseconds)."""

    p50: float
    p99: float
    max: float

    @classmethod
    def of(cls, values_us: np.ndarray[Any, np.dtype[np.float64]]) -> Percentiles:
        """The percentiles of ``values_us`` (zeros when empty)."""
        if values_us.size == 0:
            return cls(0.0, 0.0, 0.0)
        return cls(*p50_p99_max(values_us))

    def to_dict(self) -> dict[str, float]:
        """``{"p50": ..., "p99": ..., "max": ...}``."""
        return {"p50": self.p50, "p99": self.p99, "max": self.max}


class TimingStats(msgspec.Struct, frozen=True):
    """Lateness of the cycle starts, execution time of the cycles' work (microseconds), load
    (execution over the period) and overrun count."""

    p50_us: float
    p99_us: float
    max_us: float
    overruns: int
    cycles: int
    overruns_machine: int
    period_us: float = 0.0
    execution_us: Percentiles = Percentiles(0.0, 0.0, 0.0)
    execution_cpu_us: Percentiles | None = Percentiles(0.0, 0.0, 0.0)
    """The cycles' CPU time from wake-up to the end of their work; ``None`` for a loop that
    does not read the thread's CPU clock (lockstep: see :class:`LoopTimer`)."""

    @property
    def load_p50(self) -> float:
        """Median execution time over the period."""
        return self.execution_us.p50 / self.period_us if self.period_us > 0 else 0.0

    @property
    def load_p99(self) -> float:
        """99th-percentile execution time over the period."""
        return self.execution_us.p99 / self.period_us if self.period_us > 0 else 0.0

    def to_dict(self) -> dict[str, object]:
        """The ``timing`` block of ``summary.json`` (and of the live ``timing`` message);
        ``execution_cpu_us`` only where it was measured."""
        timing: dict[str, object] = {
            "lateness_us": {"p50": self.p50_us, "p99": self.p99_us, "max": self.max_us},
            "overruns": self.overruns,
            "overruns_machine": self.overruns_machine,
            "cycles": self.cycles,
            "period_us": self.period_us,
            "execution_us": self.execution_us.to_dict(),
        }
        if self.execution_cpu_us is not None:
            timing["execution_cpu_us"] = self.execution_cpu_us.to_dict()
        timing["load"] = {"p50": self.load_p50, "p99": self.load_p99}
        return timing


class LoopTimer:
    """Waits for each cycle's absolute deadline and records how late the wake-up was.

    ``cpu_time`` is the thread's CPU clock, read at each wake-up and end of work for the
    cycles' CPU execution times and the overruns' causes. ``None`` reads no CPU clock (a
    system call each time, 1-2 us): for a lockstep run, whose cycles never wait nor overrun
    and whose execution times are on the wall clock anyway; the warm-up, the capacity
    check's measurement, reads it.
    """

    def __init__(
        self,
        clock: Clock,
        period_s: float,
        max_cycles: int,
        cpu_time: Callable[[], float] | None = time.thread_time,
        work_clock: Callable[[], float] = time.perf_counter,
    ) -> None:
        if not period_s > 0.0:
            raise ValueError(f"period must be > 0, got {period_s}")
        self._clock = clock
        self._period_s = period_s
        self._start_s = clock.now()
        # written through now (``np.zeros`` would leave the pages to the first write): the
        # run's memory is its own before the first cycle, with no page fault every 512
        # cycles of the loop
        self._lateness_s = np.full(max(max_cycles, 1), 0.0)
        self._execution_s = np.full(max(max_cycles, 1), 0.0)
        self._execution_cpu_s = np.full(max(max_cycles, 1), 0.0)
        self._work_clock = work_clock
        self._work_start_s = 0.0
        self._executed = 0
        self._cycles = 0
        self._overruns = 0
        self._cpu_time = cpu_time
        self._woke_s = self._woke_cpu_s = self._woke_late_s = 0.0
        self._overran = False
        self._machine_chain = False
        self._overruns_machine = 0

    def deadline(self, cycle: int) -> float:
        """Absolute clock time at which ``cycle`` is due."""
        return self._start_s + cycle * self._period_s

    def wait(self, cycle: int, idle: Callable[[float], None] | None = None) -> float:
        """Sleep until ``cycle`` is due; record and return its lateness in seconds.

        ``idle(until_s)``, when given, has the wait first, up to ``IDLE_MARGIN_S`` before the
        deadline (it must return by then): a loop can block on its inputs there instead of
        sleeping.
        """
        deadline = self.deadline(cycle)
        if idle is not None:
            idle(deadline - IDLE_MARGIN_S)
        self._clock.sleep_until(deadline)
        self._woke_s = now = self._clock.now()
        if self._cpu_time is not None:
            self._woke_cpu_s = self._cpu_time()
        self._work_start_s = self._work_clock()
        self._woke_late_s = lateness = now - deadline
        if self._cycles < self._lateness_s.size:
            self._lateness_s[self._cycles] = lateness
        self._cycles += 1
        return lateness

    def work_done(self) -> float:
        """Mark the end of the current cycle's own work; record and return its execution time
        in seconds (the slack's work that follows is not part of it)."""
        executed = self._work_clock() - self._work_start_s
        index = self._executed
        if index < self._execution_s.size:
            self._execution_s[index] = executed
            if self._cpu_time is not None:
                self._execution_cpu_s[index] = self._cpu_time() - self._woke_cpu_s
            self._executed = index + 1
        return executed

    def finish(self, cycle: int) -> bool:
        """Mark ``cycle``'s work done; return ``True`` (and count it) if it overran."""
        now = self._clock.now()
        overran = now > self.deadline(cycle + 1)
        if overran:
            self._overruns += 1
            half = 0.5 * self._period_s
            off_cpu_s = 0.0  # without a CPU clock none of it is known to be the machine's
            if self._cpu_time is not None:
                off_cpu_s = (now - self._woke_s) - (self._cpu_time() - self._woke_cpu_s)
            if self._overran:  # catching up: the run of overruns keeps its cause
                machine = self._machine_chain or off_cpu_s >= half
            else:
                machine = off_cpu_s >= half or self._woke_late_s >= half
            self._machine_chain = machine
            self._overruns_machine += machine
        self._overran = overran
        return overran

    @property
    def overruns(self) -> int:
        """Cycles whose work ended after the next deadline."""
        return self._overruns

    @property
    def overruns_machine(self) -> int:
        """Of :attr:`overruns`, those put down to the machine (see the module docstring)."""
        return self._overruns_machine

    @property
    def period_s(self) -> float:
        """The loop's period."""
        return self._period_s

    def stats(self, last: int | None = None, skip: int = 0) -> TimingStats:
        """Percentiles of the lateness and execution times recorded so far, or of the ``last``
        cycles only, leaving out the first ``skip`` cycles.

        The live monitor asks for a recent window: a percentile over the whole run grows in
        cost with the run and would itself make the loop late.
        """
        lateness = Percentiles.of(self._window(self._lateness_s, self._cycles, last, skip))
        return TimingStats(
            p50_us=lateness.p50,
            p99_us=lateness.p99,
            max_us=lateness.max,
            overruns=self._overruns,
            cycles=self._cycles,
            overruns_machine=self._overruns_machine,
            period_us=self._period_s * 1e6,
            execution_us=Percentiles.of(
                self._window(self._execution_s, self._executed, last, skip)
            ),
            execution_cpu_us=Percentiles.of(
                self._window(self._execution_cpu_s, self._executed, last, skip)
            )
            if self._cpu_time is not None
            else None,
        )

    @staticmethod
    def _window(
        seconds: np.ndarray[Any, np.dtype[np.float64]], count: int, last: int | None, skip: int
    ) -> np.ndarray[Any, np.dtype[np.float64]]:
        """The recorded part of ``seconds`` (``count`` values) as microseconds, windowed."""
        end = min(count, seconds.size)
        start = skip if last is None else max(skip, end - last)
        return seconds[start:end] * 1e6

    def execution_us(self) -> np.ndarray[Any, np.dtype[np.float64]]:
        """Every recorded execution time, microseconds (for the summary's histogram)."""
        return self._window(self._execution_s, self._executed, None, 0)
