"""Typed FCC events: every lane and SAS state change, in order, for the monitor and recorder."""

from __future__ import annotations

from enum import Enum

import msgspec


class EventKind(Enum):
    """What changed. Values are the names used on the wire (zenoh ``events``, ``events.jsonl``)."""

    LANE_SUSPECT = "lane_suspect"
    """A monitor saw a miscompare on the lane; not yet confirmed by the persistence count."""
    LANE_REINSTATED = "lane_reinstated"
    """A suspect lane's miscompare cleared before the persistence count: back to healthy."""
    LANE_FAILED = "lane_failed"
    """A lane failure was confirmed and the lane isolated (latched, never reinstated)."""
    SAS_ENGAGED = "sas_engaged"
    SAS_DISENGAGED = "sas_disengaged"
    PASSIVE_FAILURE = "passive_failure"
    """An unresolvable disagreement: the summed SAS output froze where it was."""
    REVERSION_MANUAL = "reversion_manual"
    """The SAS contribution is being removed: the surface follows the pilot alone."""


class FccEvent(msgspec.Struct, frozen=True):
    """One state change at bench time ``t_s``.

    ``lane`` is the lane concerned (``""`` for system-level events), ``signal`` the monitored
    signal that caused it (``"q"``, ``"eta"``, ... or ``""``), ``reason`` a short human text.
    """

    t_s: float
    kind: EventKind
    lane: str = ""
    signal: str = ""
    reason: str = ""

    def to_dict(self) -> dict[str, str | float]:
        """JSON-ready form, ``kind`` as its string value."""
        return {
            "t_s": self.t_s,
            "kind": self.kind.value,
            "lane": self.lane,
            "signal": self.signal,
            "reason": self.reason,
        }
