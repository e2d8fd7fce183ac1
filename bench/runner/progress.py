"""A one-line progress display on the terminal: sim time, real-time ratio, cycle load, SAS and
lane states."""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import TextIO

from bench.runner.rig import BenchRig

_REFRESH_S = 0.25


class ProgressLine:
    """Rewrites one stderr line at most four times a second."""

    def __init__(self, duration_s: float, stream: TextIO = sys.stderr) -> None:
        self._duration_s = duration_s
        self._stream = stream
        self._start = time.monotonic()
        self._next = 0.0
        self._shown = False

    def update(self, t_s: float, rig: BenchRig, load: Callable[[], float]) -> None:
        """Show the run at sim time ``t_s`` if the last refresh is old enough; ``load()`` is
        the recent cycles' p99 execution time over the period (asked only then)."""
        wall = time.monotonic() - self._start
        if wall < self._next:
            return
        self._next = wall + _REFRESH_S
        ratio = t_s / wall if wall > 0 else 0.0
        health = rig.manager.lanes.health
        lanes = " ".join(f"{lane}:{health[lane].value}" for lane in rig.lanes)
        width = 24
        filled = int(width * min(t_s / self._duration_s, 1.0))
        bar = "#" * filled + "." * (width - filled)
        self._stream.write(
            f"\r[{bar}] {t_s:6.2f}/{self._duration_s:.1f} s  x{ratio:5.2f}  "
            f"load {load():4.0%}  "
            f"SAS {rig.sas_state.value:<7}  {lanes}  "
        )
        self._stream.flush()
        self._shown = True

    def close(self) -> None:
        """End the line."""
        if self._shown:
            self._stream.write("\n")
            self._stream.flush()
            self._shown = False
