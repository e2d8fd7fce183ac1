"""Disengage-transient measurement: how much the aircraft moves after a failure event.

For every failure or disengage event the meter takes the last observed aircraft state before
the event as the baseline, then the peak absolute change over ``window_s`` after it of the
surface angles (the largest of the three), the body rates and the normal load factor, and
compares each with its limit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from bench.fcc.config import TransientLimits
from bench.fcc.events import EventKind, FccEvent
from plant.state import AircraftState

MEASURED_KINDS = frozenset(
    {
        EventKind.LANE_FAILED,
        EventKind.PASSIVE_FAILURE,
        EventKind.REVERSION_MANUAL,
        EventKind.SAS_DISENGAGED,
    }
)
"""Events that open a transient window by default."""


@dataclass(frozen=True, slots=True)
class TransientRecord:
    """The peak changes after one event (degrees, deg/s and g: this is a report value).

    ``complete`` is false when the run ended before the window did.
    """

    t_s: float
    event: str
    lane: str
    peak_delta_surface_deg: float
    peak_delta_q_dps: float
    peak_delta_p_dps: float
    peak_delta_r_dps: float
    peak_delta_nz_g: float
    within_limits: bool
    complete: bool

    def to_dict(self) -> dict[str, str | float | bool]:
        """JSON-ready form."""
        return {
            "t_s": self.t_s,
            "event": self.event,
            "lane": self.lane,
            "peak_delta_surface_deg": self.peak_delta_surface_deg,
            "peak_delta_q_dps": self.peak_delta_q_dps,
            "peak_delta_p_dps": self.peak_delta_p_dps,
            "peak_delta_r_dps": self.peak_delta_r_dps,
            "peak_delta_nz_g": self.peak_delta_nz_g,
            "within_limits": self.within_limits,
            "complete": self.complete,
        }


class _Window:
    """One open measurement window."""

    def __init__(self, event: FccEvent, baseline: AircraftState) -> None:
        self.event = event
        self.baseline = baseline
        self.surface = self.q = self.p = self.r = self.nz = 0.0

    def observe(self, state: AircraftState) -> None:
        base = self.baseline
        self.surface = max(
            self.surface,
            abs(state.surfaces.eta_rad - base.surfaces.eta_rad),
            abs(state.surfaces.xi_rad - base.surfaces.xi_rad),
            abs(state.surfaces.zeta_rad - base.surfaces.zeta_rad),
        )
        self.q = max(self.q, abs(state.q - base.q))
        self.p = max(self.p, abs(state.p - base.p))
        self.r = max(self.r, abs(state.r - base.r))
        self.nz = max(self.nz, abs(state.nz_g - base.nz_g))

    def record(self, limits: TransientLimits, complete: bool) -> TransientRecord:
        within = (
            self.surface <= limits.surface_rad
            and self.q <= limits.q_rad_s
            and self.p <= limits.p_rad_s
            and self.r <= limits.r_rad_s
            and self.nz <= limits.nz_g
        )
        return TransientRecord(
            t_s=self.event.t_s,
            event=self.event.kind.value,
            lane=self.event.lane,
            peak_delta_surface_deg=math.degrees(self.surface),
            peak_delta_q_dps=math.degrees(self.q),
            peak_delta_p_dps=math.degrees(self.p),
            peak_delta_r_dps=math.degrees(self.r),
            peak_delta_nz_g=self.nz,
            within_limits=within,
            complete=complete,
        )


class TransientMeter:
    """Feed it the plant states (``observe``: every one while ``watching``, else at least the
    one just before each FCC event) and every FCC event (``on_event``).

    ``records`` collects one ``TransientRecord`` per measured event, in event order, as each
    window closes; ``finish`` closes the windows still open at the end of a run.
    """

    def __init__(
        self, limits: TransientLimits, kinds: frozenset[EventKind] = MEASURED_KINDS
    ) -> None:
        self.limits = limits
        self.kinds = kinds
        self.records: list[TransientRecord] = []
        self._open: list[_Window] = []
        self._last: AircraftState | None = None

    def on_event(self, event: FccEvent) -> None:
        """Open a window for ``event`` if its kind is measured (needs one state observed)."""
        if event.kind in self.kinds and self._last is not None:
            self._open.append(_Window(event, self._last))

    @property
    def watching(self) -> bool:
        """Whether a window is open, so every state must be observed; otherwise only the
        states that may be an event's baseline (those of the cycles that can raise one)."""
        return bool(self._open)

    def observe(self, state: AircraftState) -> list[TransientRecord]:
        """Account one plant state; returns the records whose window closed with it."""
        self._last = state
        closed: list[TransientRecord] = []
        still_open: list[_Window] = []
        for window in self._open:
            window.observe(state)
            if state.t_s - window.event.t_s >= self.limits.window_s - 1e-12:
                closed.append(window.record(self.limits, complete=True))
            else:
                still_open.append(window)
        self._open = still_open
        self.records.extend(closed)
        return closed

    def finish(self) -> list[TransientRecord]:
        """Close every open window (marked incomplete) and return their records."""
        closed = [window.record(self.limits, complete=False) for window in self._open]
        self._open = []
        self.records.extend(closed)
        return closed
