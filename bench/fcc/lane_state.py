"""The lane state machine: healthy → suspect → failed, with events for every change.

* A lane becomes **suspect** on its first miscompare and goes back to **healthy**
  (``lane_reinstated``) when the miscompare clears before the persistence count.
* A confirmed failure makes it **failed**. Failed is latched for the rest of the run: a lane
  that has once been confirmed bad is not trusted again in flight (reinstating it would be a
  maintenance action), so there is no automatic return from failed.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from enum import StrEnum
from types import MappingProxyType

from bench.fcc.events import EventKind, FccEvent
from bench.fcc.monitors import Failure, Miscompare


class LaneHealth(StrEnum):
    """Health of one lane (sensor, computer and actuator together)."""

    HEALTHY = "healthy"
    SUSPECT = "suspect"
    FAILED = "failed"


class LaneStateMachine:
    """Health of every lane of an architecture, driven by the monitors' verdicts."""

    def __init__(self, lanes: Iterable[str]) -> None:
        self._health = {lane: LaneHealth.HEALTHY for lane in lanes}
        self._unfailed = tuple(self._health)
        self._snapshot: Mapping[str, LaneHealth] | None = None

    @property
    def health(self) -> Mapping[str, LaneHealth]:
        """Read-only view of every lane's health."""
        return MappingProxyType(self._health)

    def snapshot(self) -> Mapping[str, LaneHealth]:
        """Read-only copy of every lane's health now (the same object until one changes)."""
        if self._snapshot is None:
            self._snapshot = MappingProxyType(dict(self._health))
        return self._snapshot

    def unfailed(self) -> tuple[str, ...]:
        """Lanes not failed (healthy or suspect), in order."""
        return self._unfailed

    def update(
        self, t_s: float, suspects: Iterable[Miscompare], failures: Iterable[Failure]
    ) -> list[FccEvent]:
        """Apply one step's verdicts (from every monitor) and return the resulting events."""
        events: list[FccEvent] = []
        health = self._health
        for failure in failures:
            if health.get(failure.lane, LaneHealth.FAILED) is not LaneHealth.FAILED:
                health[failure.lane] = LaneHealth.FAILED
                events.append(
                    FccEvent(
                        t_s, EventKind.LANE_FAILED, failure.lane, failure.signal, failure.reason
                    )
                )
        if events:
            self._unfailed = tuple(lane for lane, h in health.items() if h is not LaneHealth.FAILED)
        if suspects or LaneHealth.SUSPECT in health.values():
            events += self._suspicions(t_s, suspects)
        if events:
            self._snapshot = None
        return events

    def _suspicions(self, t_s: float, suspects: Iterable[Miscompare]) -> list[FccEvent]:
        """Healthy lanes miscomparing now become suspect, suspect ones that no longer do healthy."""
        events: list[FccEvent] = []
        suspect_now: dict[str, Miscompare] = {}
        for miscompare in suspects:
            suspect_now.setdefault(miscompare.lane, miscompare)
        for lane, health in list(self._health.items()):
            if health is LaneHealth.HEALTHY and lane in suspect_now:
                self._health[lane] = LaneHealth.SUSPECT
                miscompare = suspect_now[lane]
                events.append(
                    FccEvent(t_s, EventKind.LANE_SUSPECT, lane, miscompare.signal, "miscompare")
                )
            elif health is LaneHealth.SUSPECT and lane not in suspect_now:
                self._health[lane] = LaneHealth.HEALTHY
                events.append(
                    FccEvent(t_s, EventKind.LANE_REINSTATED, lane, "", "miscompare cleared")
                )
        return events
