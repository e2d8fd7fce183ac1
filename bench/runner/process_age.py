"""How long this process has existed: the start-up figure of a run (time to its first cycle)."""

from __future__ import annotations

import os
import time
from pathlib import Path


def process_age_s() -> float | None:
    """Seconds since this process started (Linux: from ``/proc``), ``None`` where unknown.

    The kernel gives the start in clock ticks since boot (10 ms at the usual 100 Hz), so the
    figure is good to about a tick.
    """
    try:
        fields = Path("/proc/self/stat").read_text().rsplit(")", 1)[1].split()
        started_ticks = int(fields[19])  # field 22 of proc(5), counted after "pid (comm)"
    except (OSError, IndexError, ValueError):
        return None
    ticks = os.sysconf("SC_CLK_TCK")
    return time.clock_gettime(time.CLOCK_BOOTTIME) - started_ticks / ticks
