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
from dataclasses import dataclass

import numpy as np

from bench.clock import Clock
from links.percentiles import p50_p99_max

IDLE_MARGIN_S = 0.0005
"""An idle task hands the wait back this long before the deadline (the clock's spin)."""


@dataclass(frozen=True, slots=True)
class TimingStats:
    """Lateness of the cycle starts (microseconds) and overrun count."""

    p50_us: float
    p99_us: float
    max_us: float
    overruns: int
    cycles: int
    overruns_machine: int

    def to_dict(self) -> dict[str, object]:
        """The ``timing`` block of ``summary.json``."""
        return {
            "lateness_us": {"p50": self.p50_us, "p99": self.p99_us, "max": self.max_us},
            "overruns": self.overruns,
            "overruns_machine": self.overruns_machine,
            "cycles": self.cycles,
        }


class LoopTimer:
    """Waits for each cycle's absolute deadline and records how late the wake-up was."""

    def __init__(
        self,
        clock: Clock,
        period_s: float,
        max_cycles: int,
        cpu_time: Callable[[], float] = time.thread_time,
    ) -> None:
        if not period_s > 0.0:
            raise ValueError(f"period must be > 0, got {period_s}")
        self._clock = clock
        self._period_s = period_s
        self._start_s = clock.now()
        self._lateness_s = np.zeros(max(max_cycles, 1))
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
        self._woke_cpu_s = self._cpu_time()
        self._woke_late_s = lateness = now - deadline
        if self._cycles < self._lateness_s.size:
            self._lateness_s[self._cycles] = lateness
        self._cycles += 1
        return lateness

    def finish(self, cycle: int) -> bool:
        """Mark ``cycle``'s work done; return ``True`` (and count it) if it overran."""
        now = self._clock.now()
        overran = now > self.deadline(cycle + 1)
        if overran:
            self._overruns += 1
            half = 0.5 * self._period_s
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

    def stats(self, last: int | None = None) -> TimingStats:
        """Percentiles of the lateness recorded so far, or of the ``last`` cycles only.

        The live monitor asks for a recent window: a percentile over the whole run grows in
        cost with the run and would itself make the loop late.
        """
        end = min(self._cycles, self._lateness_s.size)
        start = 0 if last is None else max(0, end - last)
        recorded = self._lateness_s[start:end] * 1e6
        if recorded.size == 0:
            return TimingStats(0.0, 0.0, 0.0, self._overruns, 0, self._overruns_machine)
        p50, p99, peak = p50_p99_max(recorded)
        return TimingStats(
            p50_us=p50,
            p99_us=p99,
            max_us=peak,
            overruns=self._overruns,
            cycles=self._cycles,
            overruns_machine=self._overruns_machine,
        )
