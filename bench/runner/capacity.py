"""The capacity check: does this host hold the scenario's cycle rate, before the run counts?

Real-time rigs report each task's execution time (TET) and refuse an overloaded task set. The
bench measures what the run will do on this host and refuses a real-time run whose p99 cycle
execution time would take more than ``[timing] max_load`` of the period (0.7 by default):

* lanes in the bench process: the lockstep warm-up that runs before the clock starts flies
  the same rig, so its execution times are the run's (its first cycles, still cold, are left
  out);
* lanes elsewhere (processes, an external FCC): the first second of the run itself, the
  bench's cycles and, for lane processes, each lane's own steps as it reports them; a run
  that fails the check there stops.

The figure judged is the cycles' CPU execution time (the thread's CPU clock from wake-up to
the end of the cycle's own work): the cost of the work on this host. Wall execution time would
also count the moments other processes had the CPU, which on a busy host made the same
warm-up's p99 move from 0.3 to 8 ms between three runs while its CPU p99 stayed at 0.32-0.37
ms; those moments are real, and the run is judged on its lateness and overruns for them.

``--force`` runs anyway; the check and its figures go into ``summary.json`` either way.
"""

from __future__ import annotations

from typing import Any

import msgspec

from bench.errors import BenchError
from bench.runner.loop_timing import TimingStats

WARM_UP_SKIP_S = 0.05
"""The first part of the warm-up, whose cycles are still cold, is not measured (the default
scenario at 1 kHz, 2026-12-18: median execution 139 us over cycles 0-24, 101-110 us from
then on)."""
PROBE_S = 1.0
"""Lanes elsewhere: the check is made on this much of the run."""
PROBE_MAX_BEHIND_PERIODS = 10.0
"""Lanes elsewhere: a run this many periods behind at the end of the probe does not fit."""


class CapacityError(BenchError):
    """A real-time run the host cannot hold: the message gives the cost and the ways out."""


class CapacityCheck(msgspec.Struct, frozen=True):
    """One capacity measurement and its judgement against ``max_load``."""

    source: str
    cycles: int
    period_us: float
    execution_p50_us: float
    execution_p99_us: float
    execution_max_us: float
    max_load: float
    forced: bool = False
    lane_loads: dict[str, float] | None = None
    behind_periods: float = 0.0
    lanes_inline: bool = False

    @classmethod
    def from_stats(
        cls,
        source: str,
        stats: TimingStats,
        cycles: int,
        max_load: float,
        *,
        forced: bool,
        lane_loads: dict[str, float] | None = None,
        behind_periods: float = 0.0,
        lanes_inline: bool = False,
    ) -> CapacityCheck:
        """The check of the cycles ``stats`` covers (timed with the thread's CPU clock)."""
        cpu = stats.execution_cpu_us
        if cpu is None:
            raise ValueError(f"capacity check of the {source}: its CPU times were not measured")
        return cls(
            source=source,
            cycles=cycles,
            period_us=stats.period_us,
            execution_p50_us=cpu.p50,
            execution_p99_us=cpu.p99,
            execution_max_us=cpu.max,
            max_load=max_load,
            forced=forced,
            lane_loads=lane_loads,
            behind_periods=behind_periods,
            lanes_inline=lanes_inline,
        )

    @property
    def load_p99(self) -> float:
        """p99 CPU execution time over the period."""
        return self.execution_p99_us / self.period_us if self.period_us > 0 else 0.0

    @property
    def fits(self) -> bool:
        """Whether the bench's cycle, every lane's step and the schedule fit the margin."""
        lanes_fit = all(load <= self.max_load for load in (self.lane_loads or {}).values())
        return (
            self.load_p99 <= self.max_load
            and lanes_fit
            and self.behind_periods < PROBE_MAX_BEHIND_PERIODS
        )

    def to_dict(self) -> dict[str, Any]:
        """The ``capacity`` block of ``summary.json``."""
        return {
            "source": self.source,
            "cycles": self.cycles,
            "period_us": self.period_us,
            "execution_cpu_us": {
                "p50": self.execution_p50_us,
                "p99": self.execution_p99_us,
                "max": self.execution_max_us,
            },
            "load_p99": self.load_p99,
            "max_load": self.max_load,
            "lane_loads_p99": self.lane_loads or {},
            "behind_periods": self.behind_periods,
            "fits": self.fits,
            "forced": self.forced,
        }

    def refusal(self, scenario_name: str) -> str:
        """The one message of a refused run: the measured cost, the period, the ways out."""
        overloaded = [
            f"lane {lane} steps at {load:.0%} of its period"
            for lane, load in (self.lane_loads or {}).items()
            if load > self.max_load
        ]
        if self.behind_periods >= PROBE_MAX_BEHIND_PERIODS:
            overloaded.append(f"the bench was {self.behind_periods:.0f} periods behind")
        extra = f" ({'; '.join(overloaded)})" if overloaded else ""
        move_lanes = ""
        if self.lanes_inline:
            move_lanes = '[redundancy] lanes = "process" (lanes on the other core), '
        return (
            f"{scenario_name}: this host cannot hold the scenario in real time: a cycle takes "
            f"{self.execution_p99_us:.0f} us of CPU at p99 (p50 {self.execution_p50_us:.0f} us, "
            f"{self.cycles} cycles of the {self.source}) of its {self.period_us:.0f} us period, "
            f"load {self.load_p99:.0%} > max_load {self.max_load:.0%}{extra}. Ways out: "
            f"--lockstep (simulated time, same results), a lower [rates] plant_hz, {move_lanes}"
            "--max-load or [timing] max_load to allow more, or --force to run anyway and be "
            "judged as usual"
        )
