"""Row 2: real-time loop lateness of the rig at 1 kHz against a bare loop doing no work.

Both use ``WallClock`` and ``LoopTimer`` (absolute deadlines, same spin), so the difference
is what the rig's work and its Python objects do to the wake-ups.
"""

from __future__ import annotations

import statistics
from typing import Any

from bench.benchmarks.profile import BenchProfile
from bench.benchmarks.results import BenchRow, finite
from bench.benchmarks.rig_runs import DEFAULT_SCENARIO, run_rig
from bench.clock import WallClock
from bench.runner.loop_timing import LoopTimer, TimingStats
from bench.scenario.model import RunMode

PERIOD_S = 0.001
P99_TARGET = 1.2


def bare_loop(duration_s: float, period_s: float = PERIOD_S) -> TimingStats:
    """Lateness of an empty loop on the same deadline scheme as the rig's."""
    cycles = round(duration_s / period_s)
    timer = LoopTimer(WallClock(), period_s, cycles)
    for k in range(cycles):
        timer.wait(k)
        timer.finish(k)
    return timer.stats()


def measure(profile: BenchProfile) -> tuple[list[BenchRow], list[dict[str, Any]]]:
    """Lateness rows (p50, p99, max) and the real-time summaries (reused for latency)."""
    summaries: list[dict[str, Any]] = []
    rig: dict[str, list[float]] = {"p50": [], "p99": [], "max": []}
    bare: dict[str, list[float]] = {"p50": [], "p99": [], "max": []}
    overruns: list[int] = []
    for repeat in range(profile.realtime_repeats):
        # alternate which goes first, so a noisy stretch of the machine hits both alike
        if repeat % 2:
            stats = bare_loop(profile.realtime_s)
            summary = run_rig(DEFAULT_SCENARIO, RunMode.REALTIME, profile.realtime_s)
        else:
            summary = run_rig(DEFAULT_SCENARIO, RunMode.REALTIME, profile.realtime_s)
            stats = bare_loop(profile.realtime_s)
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
