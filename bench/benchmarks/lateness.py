"""Row 2: real-time loop lateness of the rig at 1 kHz against a bare loop doing no work.

Both use ``WallClock`` and ``LoopTimer`` (absolute deadlines) and wait the same way on the
same CPU: where the rig's loop has a CPU of its own and spins between its cycles
(``[timing] busy_wait``), so does the bare loop, on that CPU. The difference is what the
rig's work and its Python objects do to the wake-ups.
"""

from __future__ import annotations

import math
import statistics
from contextlib import nullcontext
from typing import Any

from bench.benchmarks.profile import BenchProfile
from bench.benchmarks.results import BenchRow, finite
from bench.benchmarks.rig_runs import DEFAULT_SCENARIO, run_rig
from bench.clock import WallClock
from bench.run_description import describe
from bench.runner.cpu_split import CpuSplit
from bench.runner.loop_timing import LoopTimer, TimingStats
from bench.runner.run import loop_spins
from bench.scenario.loader import load_scenario
from bench.scenario.model import RunMode

PERIOD_S = 0.001
P99_TARGET = 1.2


def bare_loop(duration_s: float, period_s: float = PERIOD_S, *, spins: bool = False) -> TimingStats:
    """Lateness of an empty loop on the rig's deadline scheme (``spins``: waiting as a loop
    with ``[timing] busy_wait`` does)."""
    cycles = round(duration_s / period_s)
    timer = LoopTimer(WallClock(spin_s=math.inf) if spins else WallClock(), period_s, cycles)
    for k in range(cycles):
        timer.wait(k)
        timer.finish(k)
    return timer.stats()


def _rig_like_bare_loop(duration_s: float) -> TimingStats:
    """The bare loop where and as the default real-time run's loop waits."""
    description = describe(load_scenario(DEFAULT_SCENARIO), mode=RunMode.REALTIME)
    timing = description.scenario.timing
    split = CpuSplit.choose(timing.loop_cpu) if timing.pin_loop else None
    with split.loop_side() if split is not None else nullcontext():
        return bare_loop(duration_s, spins=loop_spins(description, split))


def measure(profile: BenchProfile) -> tuple[list[BenchRow], list[dict[str, Any]]]:
    """Lateness rows (p50, p99, max) and the real-time summaries (reused for latency)."""
    summaries: list[dict[str, Any]] = []
    rig: dict[str, list[float]] = {"p50": [], "p99": [], "max": []}
    bare: dict[str, list[float]] = {"p50": [], "p99": [], "max": []}
    overruns: list[int] = []
    for repeat in range(profile.realtime_repeats):
        # alternate which goes first, so a noisy stretch of the machine hits both alike
        if repeat % 2:
            stats = _rig_like_bare_loop(profile.realtime_s)
            summary = run_rig(DEFAULT_SCENARIO, RunMode.REALTIME, profile.realtime_s)
        else:
            summary = run_rig(DEFAULT_SCENARIO, RunMode.REALTIME, profile.realtime_s)
            stats = _rig_like_bare_loop(profile.realtime_s)
        summaries.append(summary)
        lateness = summary["timing"]["lateness_us"]
        overruns.append(int(summary["timing"]["overruns"]))
        for key, value in (("p50", stats.p50_us), ("p99", stats.p99_us), ("max", stats.max_us)):
            rig[key].append(finite(float(lateness[key])))
            bare[key].append(finite(value))
    cycles = round(profile.realtime_s / PERIOD_S)
    rows = []
    for key in ("p50", "p99", "max"):
        bench_value = statistics.median(rig[key])
        base_value = statistics.median(bare[key])
        is_p99 = key == "p99"
        rows.append(
            BenchRow(
                f"real-time lateness {key} (1 kHz, {profile.realtime_s:g} s)",
                "us",
                bench_value,
                base_value,
                "bare loop",
                f"<= {P99_TARGET:g} x bare" if is_p99 else "",
                bench_value <= P99_TARGET * base_value if is_p99 else None,
                f"medians of {len(overruns)} rig / bare pair(s); rig overruns: "
                f"{statistics.median(overruns):.0f} of {cycles} cycles"
                if is_p99
                else "",
            )
        )
    return rows, summaries
