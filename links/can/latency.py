"""AHRS-sample-to-command latency per lane, measured on one clock only.

How it traces: an AHRS frame's message code is ``seq % 256`` of its sample; an FCC lane copies
that code of the sample it computed a command from into the service code of its command
frames. The bench notes the monotonic time at which it sent each sample (a 256-slot ring per
lane keyed by ``seq % 256``) and, when a command arrives, looks up the send time of the code
it carries: latency = receive time - send time, both read on the bench's clock. The FCC's
clock never enters, so processes (or machines) need no clock synchronisation.

Limits: a command must arrive within 256 samples of its source (1.28 s at 200 Hz), otherwise
the slot has been reused; ``max_latency_s`` discards matches older than that. Only the first
command per sample is counted (later ones computed from the same sample are ``duplicates``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from links.can.canaerospace import CODE_MODULUS
from links.percentiles import p50_p99_max


@dataclass(frozen=True, slots=True)
class LatencyStats:
    """Latency summary of one lane in seconds (NaN when ``n`` is 0)."""

    n: int
    p50_s: float
    p99_s: float
    max_s: float
    unmatched: int
    duplicates: int


class _LaneRing:
    __slots__ = ("duplicates", "latencies", "matched", "sent", "unmatched")

    def __init__(self) -> None:
        self.sent = [math.nan] * CODE_MODULUS
        self.matched = [True] * CODE_MODULUS
        self.latencies: list[float] = []
        self.unmatched = 0
        self.duplicates = 0


class LatencyTracker:
    """Send time stamps of AHRS samples and the latencies of the commands that answer them."""

    def __init__(self, max_latency_s: float = 1.0) -> None:
        self._max = max_latency_s
        self._lanes: dict[str, _LaneRing] = {}

    def _ring(self, lane: str) -> _LaneRing:
        ring = self._lanes.get(lane)
        if ring is None:
            ring = self._lanes[lane] = _LaneRing()
        return ring

    def note_sample_sent(self, lane: str, seq: int, t_mono: float) -> None:
        """Record that sample ``seq`` of ``lane`` left the bench at ``t_mono``."""
        ring = self._ring(lane)
        slot = seq % CODE_MODULUS
        ring.sent[slot] = t_mono
        ring.matched[slot] = False

    def note_command_received(self, lane: str, source_code: int, t_mono: float) -> float | None:
        """Latency of a command carrying ``source_code`` received at ``t_mono``, if traceable."""
        ring = self._ring(lane)
        slot = source_code % CODE_MODULUS
        sent = ring.sent[slot]
        if math.isnan(sent) or not 0.0 <= t_mono - sent <= self._max:
            ring.unmatched += 1
            return None
        if ring.matched[slot]:
            ring.duplicates += 1
            return None
        ring.matched[slot] = True
        latency = t_mono - sent
        ring.latencies.append(latency)
        return latency

    def lanes(self) -> list[str]:
        """Lanes seen so far, sorted."""
        return sorted(self._lanes)

    def latencies(self, lane: str) -> list[float]:
        """Every counted latency of ``lane`` in seconds, in arrival order (a copy)."""
        return list(self._ring(lane).latencies)

    def stats(self, lane: str, last: int | None = None) -> LatencyStats:
        """p50, p99, max and count of ``lane``'s latencies (only the ``last`` ones if given)."""
        ring = self._ring(lane)
        latencies = ring.latencies if last is None else ring.latencies[-last:]
        if not latencies:
            return LatencyStats(0, math.nan, math.nan, math.nan, ring.unmatched, ring.duplicates)
        p50, p99, peak = p50_p99_max(latencies)
        return LatencyStats(
            n=len(latencies),
            p50_s=p50,
            p99_s=p99,
            max_s=peak,
            unmatched=ring.unmatched,
            duplicates=ring.duplicates,
        )
