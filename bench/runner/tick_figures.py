"""The percentiles of one monitor tick, worked out once for all who report them.

At every monitor tick the live zenoh monitor (``hilbench/<run>/timing``, ``.../latency/...``)
and the recording (``/timing``, ``/latency/<link>`` in ``run.mcap``) report the same recent
timing and latency percentiles. Each takes sorts of the recent windows (about 50 us for the
timing, 15 us for a lane's latencies); a :class:`TickFigures` makes them once, when the first
of them is sent, in the cycles' slack.
"""

from __future__ import annotations

from typing import Any

from bench.runner.loop_timing import LoopTimer
from links.can.latency import LatencyTracker

TIMING_WINDOW = 1000
"""Cycles the timing percentiles cover (the summary covers the whole run)."""
LATENCY_WINDOW = 200
"""Latest latencies per lane the latency percentiles cover."""


class TickFigures:
    """One tick's timing and per-lane latency figures, each computed at its first use."""

    def __init__(self, timer: LoopTimer, tracker: LatencyTracker) -> None:
        self._timer = timer
        self._tracker = tracker
        self._timing: dict[str, Any] | None = None
        self._latency: dict[str, dict[str, float]] = {}

    def timing(self) -> dict[str, Any]:
        """The last ``TIMING_WINDOW`` cycles' lateness, execution and load percentiles and
        the overruns so far (treat as read-only: it is shared)."""
        if self._timing is None:
            timer = self._timer
            self._timing = {**timer.stats(last=TIMING_WINDOW).to_dict(), "overruns": timer.overruns}
        return self._timing

    def latency(self, lane: str) -> dict[str, float]:
        """``lane``'s recent latencies to the command received (``p50_us`` ...) and to the
        command applied by the manager (``applied_p50_us`` ...); read-only, shared."""
        figures = self._latency.get(lane)
        if figures is None:
            tracker = self._tracker
            latency = tracker.stats(lane, last=LATENCY_WINDOW)
            applied = tracker.stats(lane, last=LATENCY_WINDOW, applied=True)
            figures = self._latency[lane] = {
                "p50_us": latency.p50_s * 1e6,
                "p99_us": latency.p99_s * 1e6,
                "max_us": latency.max_s * 1e6,
                "n": latency.n,
                "applied_p50_us": applied.p50_s * 1e6,
                "applied_p99_us": applied.p99_s * 1e6,
                "applied_n": applied.n,
            }
        return figures
