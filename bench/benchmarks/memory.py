"""Row 5: peak RSS of a real-time run and its growth, measured in a clean child process.

The baseline is a child that imports the same modules and sleeps as long. Growth compares
the median RSS of the first and of the last window of the run.
"""

from __future__ import annotations

import json
import statistics
import subprocess
import sys
from typing import Any

from bench.benchmarks.profile import BenchProfile
from bench.benchmarks.results import BenchRow, finite

GROWTH_TARGET_PCT = 5.0
MIB = 1024 * 1024


def _child(duration_s: float, idle: bool) -> dict[str, Any]:
    command = [sys.executable, "-m", "bench.benchmarks.memory_child", str(duration_s)]
    if idle:
        command.append("--idle")
    result = subprocess.run(
        command, capture_output=True, text=True, timeout=duration_s * 10 + 60, check=False
    )
    if result.returncode != 0:
        raise RuntimeError(f"memory child failed: {result.stderr.strip()[-500:]}")
    data: dict[str, Any] = json.loads(result.stdout.strip().splitlines()[-1])
    return data


def _growth_pct(samples: list[list[float]], window_s: float) -> float:
    end = samples[-1][0]
    first = [rss for t, rss in samples if t <= window_s]
    last = [rss for t, rss in samples if t >= end - window_s]
    if not first or not last:
        raise RuntimeError("too few RSS samples for the growth windows")
    return 100.0 * (statistics.median(last) / statistics.median(first) - 1.0)


def measure(profile: BenchProfile) -> list[BenchRow]:
    """Peak RSS (MiB) against the idle child, and growth (%) against the idle child's."""
    run = _child(profile.memory_s, idle=False)
    idle = _child(profile.memory_s, idle=True)
    window = profile.memory_window_s
    growth = finite(_growth_pct(run["samples"], window))
    idle_growth = finite(_growth_pct(idle["samples"], window))
    return [
        BenchRow(
            f"peak RSS, {profile.memory_s:g} s real-time run",
            "MiB",
            finite(run["peak_rss_kib"] / 1024),
            finite(idle["peak_rss_kib"] / 1024),
            "same imports, idle",
        ),
        BenchRow(
            f"RSS growth, first vs last {window:g} s",
            "%",
            growth,
            idle_growth,
            "idle child",
            f"< {GROWTH_TARGET_PCT:g} %",
            growth < GROWTH_TARGET_PCT,
            "ratio not meaningful near 0",
        ),
    ]
