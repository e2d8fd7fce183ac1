"""Disengage-transient measurement: how much the aircraft moves after a failure event.

For every failure or disengage event the meter takes the last observed aircraft state before
the event as the baseline, then the peak absolute change over ``window_s`` after it of the
surface angles (the largest of the three, or four with a collective), the body rates and the
normal load factor, and compares each with its limit.

Measured that way, a failure during a pilot input is blamed for the input's own motion. With
a :class:`ReferenceTrack` (the same run flown without its faults: in lockstep, the same seed
replayed) the meter also takes, cycle by cycle over the window, the peak absolute difference
between the run and the reference (``vs_reference_*``): the motion the failure caused. In
real time the reference is flown beside the run by a helper process
(``bench.runner.reference_process``), so a window is compared when it closes, once the
reference's states for it have come. The
record says which reference its limits were judged on (``reference``): ``no_fault_replay``
when there was a track, else ``pre_event_state``; the ``peak_delta_*`` figures keep their
meaning (change from the state before the event) either way.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Protocol

import msgspec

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


PRE_EVENT_STATE = "pre_event_state"
NO_FAULT_REPLAY = "no_fault_replay"

ReferenceValues = tuple[float, float, float, float, float, float, float, float]
"""eta, xi, zeta (rad), q, p, r (rad/s), nz (g), collective (rad) of one plant state."""
_SURFACE_VALUES = (0, 1, 2, 7)
"""Where the surfaces (the collective last, 0 on an aircraft without one) sit in them."""


def reference_values(state: AircraftState) -> ReferenceValues:
    """What a reference track keeps of a state."""
    surfaces = state.surfaces
    return (
        surfaces.eta_rad,
        surfaces.xi_rad,
        surfaces.zeta_rad,
        state.q,
        state.p,
        state.r,
        state.nz_g,
        surfaces.collective_rad,
    )


class TransientReference(Protocol):
    """The reference run's plant states, whole from the start (:class:`ReferenceTrack`) or
    arriving as a helper process flies it (``bench.runner.reference_process``)."""

    def at(self, t_s: float) -> ReferenceValues | None:
        """The reference's state at ``t_s`` (a plant step), ``None`` where it has none."""

    def ready_until(self, t_s: float) -> bool:
        """Whether every state up to ``t_s`` is in (or will never come); never blocks."""

    def wait_until(self, t_s: float) -> None:
        """Wait a bounded time for the states up to ``t_s`` (the run's end)."""


class ReferenceTrack(msgspec.Struct, frozen=True):
    """The plant states of the reference run, one per plant step from step ``first_step``
    (the state at ``t = step * dt_s``), all of them."""

    dt_s: float
    first_step: int
    values: Sequence[ReferenceValues]

    def at(self, t_s: float) -> ReferenceValues | None:
        """The reference's state at ``t_s`` (a plant step), ``None`` outside the track."""
        index = round(t_s / self.dt_s) - self.first_step
        return self.values[index] if 0 <= index < len(self.values) else None

    def ready_until(self, t_s: float) -> bool:
        """Always: the track is whole."""
        return True

    def wait_until(self, t_s: float) -> None:
        """Nothing to wait for."""


class VersusReference(msgspec.Struct, frozen=True):
    """Peak absolute differences from the reference over a window (deg, deg/s, g)."""

    surface_deg: float
    q_dps: float
    p_dps: float
    r_dps: float
    nz_g: float


class TransientRecord(msgspec.Struct, frozen=True):
    """The peak changes after one event (degrees, deg/s and g: this is a report value).

    ``complete`` is false when the run ended before the window did. ``versus_reference``
    is the peak difference from the reference run, when there was one (``reference`` says
    which the limits were judged on).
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
    versus_reference: VersusReference | None = None

    @property
    def reference(self) -> str:
        """What the limits were judged against: the no-fault replay or the pre-event state."""
        return PRE_EVENT_STATE if self.versus_reference is None else NO_FAULT_REPLAY

    def to_dict(self) -> dict[str, str | float | bool | None]:
        """JSON-ready form (``vs_reference_*`` are ``None`` without a reference)."""
        versus = self.versus_reference
        return {
            "t_s": self.t_s,
            "event": self.event,
            "lane": self.lane,
            "peak_delta_surface_deg": self.peak_delta_surface_deg,
            "peak_delta_q_dps": self.peak_delta_q_dps,
            "peak_delta_p_dps": self.peak_delta_p_dps,
            "peak_delta_r_dps": self.peak_delta_r_dps,
            "peak_delta_nz_g": self.peak_delta_nz_g,
            "reference": self.reference,
            "vs_reference_surface_deg": None if versus is None else versus.surface_deg,
            "vs_reference_q_dps": None if versus is None else versus.q_dps,
            "vs_reference_p_dps": None if versus is None else versus.p_dps,
            "vs_reference_r_dps": None if versus is None else versus.r_dps,
            "vs_reference_nz_g": None if versus is None else versus.nz_g,
            "within_limits": self.within_limits,
            "complete": self.complete,
        }


class _Window:
    """One open measurement window."""

    def __init__(
        self, event: FccEvent, baseline: AircraftState, reference: TransientReference | None
    ) -> None:
        self.event = event
        self.baseline = baseline
        self.reference = reference
        self.surface = self.q = self.p = self.r = self.nz = 0.0
        self.last_t_s = event.t_s
        self.run: list[tuple[float, ReferenceValues]] = []
        """The run's states over the window, compared with the reference's when it closes
        (a reference flown beside the run may not have reached them yet)."""

    def observe(self, state: AircraftState) -> None:
        base = self.baseline
        self.surface = max(
            self.surface,
            abs(state.surfaces.eta_rad - base.surfaces.eta_rad),
            abs(state.surfaces.xi_rad - base.surfaces.xi_rad),
            abs(state.surfaces.zeta_rad - base.surfaces.zeta_rad),
            abs(state.surfaces.collective_rad - base.surfaces.collective_rad),
        )
        self.q = max(self.q, abs(state.q - base.q))
        self.p = max(self.p, abs(state.p - base.p))
        self.r = max(self.r, abs(state.r - base.r))
        self.nz = max(self.nz, abs(state.nz_g - base.nz_g))
        self.last_t_s = state.t_s
        if self.reference is not None:
            self.run.append((state.t_s, reference_values(state)))

    def _versus(self) -> list[float] | None:
        """Peak differences from the reference (surface, q, p, r, nz), ``None`` when the
        reference has none of the window's states."""
        if self.reference is None:
            return None
        versus = [0.0] * 5
        compared = False
        for t_s, run in self.run:
            ref = self.reference.at(t_s)
            if ref is None:
                continue
            compared = True
            versus[0] = max(versus[0], *(abs(run[i] - ref[i]) for i in _SURFACE_VALUES))
            for slot, i in ((1, 3), (2, 4), (3, 5), (4, 6)):
                versus[slot] = max(versus[slot], abs(run[i] - ref[i]))
        return versus if compared else None

    def record(self, limits: TransientLimits, complete: bool) -> TransientRecord:
        found = self._versus()
        surface, q, p, r, nz = (
            (self.surface, self.q, self.p, self.r, self.nz) if found is None else tuple(found)
        )
        within = (
            surface <= limits.surface_rad
            and q <= limits.q_rad_s
            and p <= limits.p_rad_s
            and r <= limits.r_rad_s
            and nz <= limits.nz_g
        )
        versus = None
        if found is not None:
            versus = VersusReference(
                surface_deg=math.degrees(found[0]),
                q_dps=math.degrees(found[1]),
                p_dps=math.degrees(found[2]),
                r_dps=math.degrees(found[3]),
                nz_g=found[4],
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
            versus_reference=versus,
        )


class TransientMeter:
    """Feed it the plant states (``observe``: every one while ``watching``, else at least the
    one just before each FCC event) and every FCC event (``on_event``).

    ``records`` collects one ``TransientRecord`` per measured event, in event order, as each
    window closes; ``finish`` closes the windows still open at the end of a run. With a
    ``reference`` each window is also measured against it (see the module docstring); a
    window whose reference states have not arrived when it closes is recorded once they have
    (its record then comes with a later state), at the latest at ``finish``.
    """

    def __init__(
        self,
        limits: TransientLimits,
        kinds: frozenset[EventKind] = MEASURED_KINDS,
        reference: TransientReference | None = None,
    ) -> None:
        self.limits = limits
        self.kinds = kinds
        self.reference = reference
        self.records: list[TransientRecord] = []
        self._open: list[_Window] = []
        self._closing: list[_Window] = []
        """Windows past their end, waiting, in event order, for the reference's states."""
        self._last: AircraftState | None = None

    def on_event(self, event: FccEvent) -> None:
        """Open a window for ``event`` if its kind is measured (needs one state observed)."""
        if event.kind in self.kinds and self._last is not None:
            self._open.append(_Window(event, self._last, self.reference))

    @property
    def watching(self) -> bool:
        """Whether a window is open or waiting to close, so every state must be observed;
        otherwise only the states that may be an event's baseline (those of the cycles that
        can raise one)."""
        return bool(self._open) or bool(self._closing)

    def observe(self, state: AircraftState) -> list[TransientRecord]:
        """Account one plant state; returns the records whose window closed with it."""
        self._last = state
        still_open: list[_Window] = []
        for window in self._open:
            window.observe(state)
            if state.t_s - window.event.t_s >= self.limits.window_s - 1e-12:
                self._closing.append(window)
            else:
                still_open.append(window)
        self._open = still_open
        return self._close_ready() if self._closing else []

    def _close_ready(self) -> list[TransientRecord]:
        """Record the waiting windows whose reference states are in, oldest first."""
        closed: list[TransientRecord] = []
        while self._closing:
            window = self._closing[0]
            if self.reference is not None and not self.reference.ready_until(window.last_t_s):
                break
            closed.append(window.record(self.limits, complete=True))
            self._closing.pop(0)
        self.records.extend(closed)
        return closed

    def finish(self) -> list[TransientRecord]:
        """Close every window (those still open marked incomplete), waiting a bounded time
        for the reference's states, and return their records."""
        if self.reference is not None and (self._closing or self._open):
            last = max(w.last_t_s for w in (*self._closing, *self._open))
            self.reference.wait_until(last)
        closed = [window.record(self.limits, complete=True) for window in self._closing]
        closed += [window.record(self.limits, complete=False) for window in self._open]
        self._closing = []
        self._open = []
        self.records.extend(closed)
        return closed
