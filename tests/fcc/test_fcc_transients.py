"""Transient measurement: peak change after an event against the value just before it."""

from __future__ import annotations

import math

import pytest

from bench.fcc.config import TransientLimits
from bench.fcc.events import EventKind, FccEvent
from bench.fcc.transients import ReferenceTrack, ReferenceValues, TransientMeter, reference_values
from plant.state import AircraftState, Surfaces


def state(t: float, q: float = 0.0, nz: float = 1.0, eta: float = 0.0) -> AircraftState:
    return AircraftState(
        t, 0.0, 0.0, q, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -nz * 9.8, nz,
        Surfaces(eta),
    )  # fmt: skip


LIMITS = TransientLimits(window_s=1.0, surface_rad=math.radians(1.0), q_rad_s=math.radians(2.0))


def test_peaks_relative_to_the_state_before_the_event() -> None:
    meter = TransientMeter(LIMITS)
    meter.observe(state(0.0, q=math.radians(1.0), eta=math.radians(0.3)))
    meter.on_event(FccEvent(0.0, EventKind.PASSIVE_FAILURE))
    meter.on_event(FccEvent(0.0, EventKind.LANE_SUSPECT, "A"))  # not a measured kind
    closed = []
    for k, (q_deg, nz, eta_deg) in enumerate([(2.5, 1.2, 0.5), (0.0, 0.9, 0.2), (1.0, 1.0, 0.3)]):
        closed += meter.observe(
            state(0.5 * (k + 1), math.radians(q_deg), nz, math.radians(eta_deg))
        )
    assert len(closed) == 1 and meter.records == closed
    record = closed[0]
    assert record.event == "passive_failure" and record.complete
    assert record.peak_delta_q_dps == pytest.approx(1.5)
    assert record.peak_delta_surface_deg == pytest.approx(0.2)
    assert record.peak_delta_nz_g == pytest.approx(0.2)
    assert record.within_limits
    assert record.to_dict()["peak_delta_q_dps"] == pytest.approx(1.5)


def test_limit_exceeded_and_unfinished_window() -> None:
    meter = TransientMeter(LIMITS)
    meter.observe(state(0.0))
    meter.on_event(FccEvent(0.0, EventKind.REVERSION_MANUAL))
    meter.observe(state(0.1, q=math.radians(-3.0)))
    assert meter.records == []
    (record,) = meter.finish()
    assert not record.complete
    assert not record.within_limits
    assert record.peak_delta_q_dps == pytest.approx(3.0)
    assert meter.finish() == []


def test_against_a_reference_the_peaks_are_the_differences_from_it() -> None:
    """The reference moves as the run does except for 0.5 deg/s of q: the failure's own
    transient is 0.5 deg/s, however much both move (1.5 deg/s from the pre-event state)."""
    dt = 0.5
    reference_q_deg = [1.0, 2.0, -0.5, 0.5]  # at t = 0, 0.5, 1.0, 1.5
    run_q_deg = [1.0, 2.5, -0.5, 1.0]
    track = ReferenceTrack(
        dt_s=dt,
        first_step=0,
        values=[
            reference_values(state(k * dt, math.radians(q))) for k, q in enumerate(reference_q_deg)
        ],
    )
    meter = TransientMeter(LIMITS, reference=track)
    meter.observe(state(0.0, math.radians(run_q_deg[0])))
    meter.on_event(FccEvent(0.0, EventKind.LANE_FAILED, "B"))
    for k, q_deg in enumerate(run_q_deg[1:], start=1):
        meter.observe(state(k * dt, math.radians(q_deg)))
    (record,) = meter.records
    assert record.peak_delta_q_dps == pytest.approx(1.5)  # the raw figure, kept
    assert record.versus_reference is not None
    assert record.versus_reference.q_dps == pytest.approx(0.5)
    assert record.versus_reference.nz_g == pytest.approx(0.0)
    assert record.within_limits  # judged on 0.5 against the 2 deg/s limit
    fields = record.to_dict()
    assert fields["reference"] == "no_fault_replay"
    assert fields["vs_reference_q_dps"] == pytest.approx(0.5)


def test_without_a_reference_the_record_says_it_used_the_pre_event_state() -> None:
    meter = TransientMeter(LIMITS)
    meter.observe(state(0.0))
    meter.on_event(FccEvent(0.0, EventKind.LANE_FAILED, "A"))
    meter.observe(state(1.0, q=math.radians(3.0)))
    (record,) = meter.records
    fields = record.to_dict()
    assert fields["reference"] == "pre_event_state"
    assert fields["vs_reference_q_dps"] is None
    assert not record.within_limits  # 3 deg/s from the pre-event state, limit 2


class _ArrivingReference:
    """A reference whose states come in when the test says (as a helper process's do)."""

    def __init__(self, track: ReferenceTrack) -> None:
        self.track = track
        self.arrived_until = -1.0
        self.waited_for: list[float] = []

    def at(self, t_s: float) -> ReferenceValues | None:
        return self.track.at(t_s) if t_s <= self.arrived_until else None

    def ready_until(self, t_s: float) -> bool:
        return t_s <= self.arrived_until

    def wait_until(self, t_s: float) -> None:
        self.waited_for.append(t_s)
        self.arrived_until = max(self.arrived_until, t_s)


def _q_track(q_deg: list[float], dt: float) -> ReferenceTrack:
    values = [reference_values(state(k * dt, math.radians(q))) for k, q in enumerate(q_deg)]
    return ReferenceTrack(dt_s=dt, first_step=0, values=values)


def test_a_window_waits_for_a_late_reference_and_measures_the_same() -> None:
    """The window's time is up before the reference's states for it have come: the record
    comes with a later state, once they have, with the figures a whole track gives."""
    dt = 0.5
    reference = _ArrivingReference(_q_track([1.0, 2.0, -0.5, 0.5, 0.0, 0.0], dt))
    run_q_deg = [1.0, 2.5, -0.5, 1.0, 0.0, 0.0]
    meter = TransientMeter(LIMITS, reference=reference)
    meter.observe(state(0.0, math.radians(run_q_deg[0])))
    meter.on_event(FccEvent(0.0, EventKind.LANE_FAILED, "B"))
    for k in (1, 2, 3):
        assert meter.observe(state(k * dt, math.radians(run_q_deg[k]))) == []
    assert meter.watching  # still observing: the window waits to be compared
    reference.arrived_until = 1.5
    (record,) = meter.observe(state(4 * dt, 0.0))
    assert record.versus_reference is not None
    assert record.versus_reference.q_dps == pytest.approx(0.5)  # as with the whole track
    assert record.peak_delta_q_dps == pytest.approx(1.5)  # the window's own states only
    assert not meter.watching


def test_at_the_end_the_meter_waits_for_the_reference() -> None:
    reference = _ArrivingReference(_q_track([0.0, 0.0, 1.0], 0.5))
    meter = TransientMeter(LIMITS, reference=reference)
    meter.observe(state(0.0))
    meter.on_event(FccEvent(0.0, EventKind.LANE_FAILED, "A"))
    meter.observe(state(0.5, q=math.radians(3.0)))
    (record,) = meter.finish()
    assert reference.waited_for == [0.5]
    assert not record.complete
    assert record.versus_reference is not None
    assert record.versus_reference.q_dps == pytest.approx(3.0)


def test_a_reference_with_none_of_the_windows_states_leaves_the_pre_event_figures() -> None:
    """A reference process that failed before the window: judged on the pre-event state."""
    reference = _ArrivingReference(_q_track([0.0], 0.5))
    meter = TransientMeter(LIMITS, reference=reference)
    meter.observe(state(0.0))
    meter.on_event(FccEvent(0.0, EventKind.LANE_FAILED, "A"))
    reference.arrived_until = 10.0  # "ready": nothing more will come
    reference.track = _q_track([], 0.5)
    (record,) = meter.observe(state(1.0, q=math.radians(3.0)))
    assert record.reference == "pre_event_state"
    assert not record.within_limits
