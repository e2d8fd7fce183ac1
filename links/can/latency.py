"""AHRS-sample-to-command latency per lane, measured on one clock only.

How it traces: an AHRS frame's message code is ``seq % 256`` of its sample; an FCC lane copies
that code of the sample it computed a command from into the service code of its command
frames. The bench notes the monotonic time at which it sent each sample (a 256-slot ring per
lane keyed by ``seq % 256``) and, when a command arrives, looks up the send time of the code
it carries: latency = receive time - send time, both read on the bench's clock. The FCC's
clock never enters, so processes (or machines) need no clock synchronisation.

The redundancy manager's use of a command is counted the same way (``note_command_applied``,
from the command's ``source_seq``): the end-to-end figure, AHRS sample to surface command
applied, which adds the wait for the manager's cycle to the way back.

Limits: a command must arrive within 256 samples of its source (1.28 s at 200 Hz), otherwise
the slot has been reused; ``max_latency_s`` discards matches older than that. Only the first
command per sample is counted (later ones computed from the same sample are ``duplicates``).
"""

from __future__ import annotations

import math
from array import array

import msgspec

from links.can.canaerospace import CODE_MODULUS
from links.percentiles import p50_p99_max


class LatencyStats(msgspec.Struct, frozen=True):
    """Latency summary of one lane in seconds (NaN when ``n`` is 0)."""

    n: int
    p50_s: float
    p99_s: float
    max_s: float
    unmatched: int
    duplicates: int


class _Matches:
    """The latencies counted at one point of a command's way (received, or applied), as
    plain doubles: 8 bytes each where a list of floats took 32, for the 1 200 a second a
    triplex run counts (2.3 MB a minute as a list)."""

    __slots__ = ("duplicates", "latencies", "matched", "unmatched")

    def __init__(self) -> None:
        self.matched = [True] * CODE_MODULUS
        self.latencies = array("d")
        self.unmatched = 0
        self.duplicates = 0


class _LaneRing:
    __slots__ = ("applied", "received", "sent")

    def __init__(self) -> None:
        self.sent = [math.nan] * CODE_MODULUS
        self.received = _Matches()
        self.applied = _Matches()


class LatencyTracker:
    """Send time stamps of AHRS samples and the latencies of the commands that answer them,
    counted twice: when a command reaches the bench and when the redundancy manager applies it."""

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
        ring.received.matched[slot] = False
        ring.applied.matched[slot] = False

    def note_command_received(self, lane: str, source_code: int, t_mono: float) -> float | None:
        """Latency of a command carrying ``source_code`` received at ``t_mono``, if traceable."""
        ring = self._ring(lane)
        return self._match(ring, ring.received, source_code, t_mono)

    def note_command_applied(self, lane: str, source_seq: int, t_mono: float) -> float | None:
        """Latency of a command computed from sample ``source_seq`` when the redundancy
        manager applies it at ``t_mono``; only its first application counts."""
        ring = self._ring(lane)
        return self._match(ring, ring.applied, source_seq, t_mono)

    def _match(self, ring: _LaneRing, matches: _Matches, code: int, t_mono: float) -> float | None:
        slot = code % CODE_MODULUS
        sent = ring.sent[slot]
        if math.isnan(sent) or not 0.0 <= t_mono - sent <= self._max:
            matches.unmatched += 1
            return None
        if matches.matched[slot]:
            matches.duplicates += 1
            return None
        matches.matched[slot] = True
        latency = t_mono - sent
        matches.latencies.append(latency)
        return latency

    def lanes(self) -> list[str]:
        """Lanes seen so far, sorted."""
        return sorted(self._lanes)

    def latencies(self, lane: str, *, applied: bool = False) -> list[float]:
        """Every counted latency of ``lane`` in seconds, in order (a copy): to the command's
        arrival, or with ``applied`` to its application."""
        ring = self._ring(lane)
        return list((ring.applied if applied else ring.received).latencies)

    def stats(self, lane: str, last: int | None = None, *, applied: bool = False) -> LatencyStats:
        """p50, p99, max and count of ``lane``'s latencies (only the ``last`` ones if given),
        to arrival or, with ``applied``, to application."""
        ring = self._ring(lane)
        matches = ring.applied if applied else ring.received
        latencies = matches.latencies if last is None else matches.latencies[-last:]
        if not latencies:
            return LatencyStats(
                0, math.nan, math.nan, math.nan, matches.unmatched, matches.duplicates
            )
        p50, p99, peak = p50_p99_max(latencies)
        return LatencyStats(
            n=len(latencies),
            p50_s=p50,
            p99_s=p99,
            max_s=peak,
            unmatched=matches.unmatched,
            duplicates=matches.duplicates,
        )
