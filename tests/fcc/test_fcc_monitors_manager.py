"""Cross-lane monitors, the lane state machine, the redundancy manager and the lane object."""

from __future__ import annotations

import json
import math

import pytest
from msgspec.structs import replace

from bench.fcc.architecture import Architecture
from bench.fcc.config import FccConfig, MonitorConfig, OutputMonitorConfig, RedundancyConfig
from bench.fcc.events import EventKind, FccEvent
from bench.fcc.lane import FccLane
from bench.fcc.lane_state import LaneHealth, LaneStateMachine
from bench.fcc.monitors import Failure, Miscompare, SensorMonitor
from bench.fcc.redundancy import RedundancyManager, SasState
from links.messages import SurfaceCommand
from plant.state import AhrsSample, Surfaces

THRESHOLD = 1.0
MONITOR = MonitorConfig(
    thresholds_rad_s={"p": THRESHOLD, "q": THRESHOLD, "r": THRESHOLD}, persistence=3
)


def rates(q: dict[str, float | None]) -> dict[str, dict[str, float | None]]:
    zeros = {lane: (None if value is None else 0.0) for lane, value in q.items()}
    return {"p": zeros, "q": q, "r": zeros}


def test_failure_only_after_exactly_the_persistence_count() -> None:
    monitor = SensorMonitor(("A", "B", "C"), MONITOR)
    good = {"A": 0.0, "B": 0.1, "C": -0.1}
    bad = {**good, "A": 5.0}
    counts = []
    for values in (bad, bad, good, bad, bad):
        _, report = monitor.update(rates(values))
        assert report.failures == ()
        counts.append([s.count for s in report.suspects if s.lane == "A"])
    assert counts == [[1], [2], [], [1], [2]]
    votes, report = monitor.update(rates(bad))
    assert report.failures == (Failure("A", "q", report.failures[0].reason),)
    assert "3 consecutive" in report.failures[0].reason
    assert votes["q"].voted == 0.1  # still the mid-value of all three at this step
    votes, report = monitor.update(rates(bad))
    assert report.failed == frozenset({"A"}) and report.failures == ()
    assert votes["q"].used == ("B", "C")
    assert votes["q"].voted == pytest.approx(0.0)


def test_a_silent_lane_is_isolated_even_with_two_lanes() -> None:
    monitor = SensorMonitor(("A", "B"), MONITOR)
    for _ in range(2):
        votes, report = monitor.update(rates({"A": 0.2, "B": None}))
        assert votes["q"].voted == 0.2 and report.failures == ()
    _, report = monitor.update(rates({"A": 0.2, "B": None}))
    assert [f.lane for f in report.failures] == ["B"]
    assert "no data" in report.failures[0].reason
    assert report.disagreements == ()


def test_two_lanes_that_disagree_cannot_be_isolated() -> None:
    monitor = SensorMonitor(("A", "B"), MONITOR)
    for step in range(3):
        votes, report = monitor.update(rates({"A": 0.0, "B": 3.0}))
        assert votes["q"].voted == 1.5
        assert {s.lane for s in report.suspects} == {"A", "B"}
        assert len(report.disagreements) == (step == 2)
    (disagreement,) = report.disagreements
    assert disagreement.lanes == ("A", "B") and disagreement.signal == "q"
    assert report.failed == frozenset()
    # Not latched: once the lanes agree again the disagreement is gone.
    _, report = monitor.update(rates({"A": 0.0, "B": 0.1}))
    assert report.disagreements == () and report.suspects == ()


def test_lane_state_machine_suspect_reinstated_failed_latched() -> None:
    machine = LaneStateMachine(("A", "B"))
    events = machine.update(1.0, [Miscompare("A", "q", 1)], [])
    assert [(e.kind, e.lane, e.signal) for e in events] == [(EventKind.LANE_SUSPECT, "A", "q")]
    assert machine.update(1.1, [Miscompare("A", "q", 2)], []) == []
    events = machine.update(1.2, [], [])
    assert [e.kind for e in events] == [EventKind.LANE_REINSTATED]
    assert machine.health["A"] is LaneHealth.HEALTHY
    events = machine.update(1.3, [], [Failure("A", "q", "hardover")])
    assert [(e.kind, e.reason) for e in events] == [(EventKind.LANE_FAILED, "hardover")]
    assert machine.update(1.4, [], [Failure("A", "q", "again")]) == []
    assert machine.update(1.5, [], []) == []
    assert machine.health["A"] is LaneHealth.FAILED
    assert machine.unfailed() == ("B",)


def command(lane: str, eta_deg: float) -> SurfaceCommand:
    return SurfaceCommand(lane, 0, 0.0, Surfaces(math.radians(eta_deg)))


def manager_for(architecture: Architecture, **changes: object) -> RedundancyManager:
    config = replace(
        RedundancyConfig(architecture=architecture),
        output_monitor=OutputMonitorConfig(persistence=3),
        **changes,
    )
    return RedundancyManager(config)


def test_output_monitor_isolates_a_triplex_lane_computer_and_runs_on() -> None:
    manager = manager_for(Architecture.TRIPLEX)
    dt = 0.005
    for k in range(5):
        commands = {"A": command("A", 0.1), "B": command("B", 0.1), "C": command("C", 3.0)}
        out = manager.step(k * dt, dt, Surfaces(), commands, Surfaces())
    kinds = [(e.kind, e.lane, e.signal) for e in manager.history]
    assert kinds == [
        (EventKind.SAS_ENGAGED, "", ""),
        (EventKind.LANE_SUSPECT, "C", "eta"),
        (EventKind.LANE_FAILED, "C", "eta"),
    ]
    assert manager.history[2].t_s == pytest.approx(2 * dt)
    assert out.sas is SasState.ENGAGED
    assert out.sas_contribution.eta_rad == pytest.approx(math.radians(0.1))


def test_actuator_disagreement_is_passive_then_manual() -> None:
    manager = manager_for(Architecture.DUPLEX, passive_hold_s=0.02)
    dt = 0.005
    stick = Surfaces(math.radians(8.0))
    jammed = Surfaces()
    commands = {"A": command("A", 8.0), "B": command("B", 8.0)}
    t = 0.0
    while manager.sas is SasState.ENGAGED:
        manager.step(t, dt, stick, commands, jammed)
        t += dt
    passive = manager.history[-1]
    assert passive.kind is EventKind.PASSIVE_FAILURE and passive.signal == "eta"
    assert "actuator model" in passive.reason
    for _ in range(4):
        out = manager.step(t, dt, stick, commands, jammed)
        t += dt
    assert out.sas is SasState.MANUAL
    assert [e.kind for e in manager.history[-2:]] == [
        EventKind.REVERSION_MANUAL,
        EventKind.SAS_DISENGAGED,
    ]


def test_simplex_failure_goes_straight_to_manual_and_pilot_can_reengage() -> None:
    manager = manager_for(Architecture.SIMPLEX)
    dt = 0.005
    for k in range(3):
        out = manager.step(k * dt, dt, Surfaces(), {"A": None}, Surfaces())
    assert out.sas is SasState.MANUAL
    assert [e.kind for e in manager.history] == [
        EventKind.SAS_ENGAGED,
        EventKind.LANE_SUSPECT,
        EventKind.LANE_FAILED,
        EventKind.REVERSION_MANUAL,
        EventKind.SAS_DISENGAGED,
    ]
    assert EventKind.PASSIVE_FAILURE not in [e.kind for e in manager.history]
    assert manager.engage(1.0) is False  # its only lane is failed


def test_pilot_disengage_and_engage_events() -> None:
    manager = manager_for(Architecture.TRIPLEX)
    commands = {lane: command(lane, 0.2) for lane in "ABC"}
    manager.step(0.0, 0.01, Surfaces(), commands, Surfaces())
    manager.disengage(0.5)
    out = manager.step(0.5, 0.01, Surfaces(), commands, Surfaces())
    assert out.sas is SasState.MANUAL
    assert manager.engage(1.0) is True
    out = manager.step(1.0, 0.01, Surfaces(), commands, Surfaces())
    assert out.sas is SasState.ENGAGED
    assert [e.kind for e in manager.history] == [
        EventKind.SAS_ENGAGED,
        EventKind.REVERSION_MANUAL,
        EventKind.SAS_DISENGAGED,
        EventKind.SAS_ENGAGED,
    ]
    assert json.loads(json.dumps([e.to_dict() for e in manager.history]))[1]["kind"] == (
        "reversion_manual"
    )


def sample(lane: str, seq: int, q: float) -> AhrsSample:
    return AhrsSample(lane, seq, 0.0, 0.0, q, 0.0, 0.0, 0.0, -9.8, 0.0, 0.0, 0.0, 0.0, (1, 0, 0, 0))


def test_lane_command_carries_its_own_sample_seq_and_votes() -> None:
    config = FccConfig(redundancy=RedundancyConfig(architecture=Architecture.DUAL_DUAL))
    lane = FccLane("C", config, 0.005)
    assert lane.group == ("C", "D")
    samples = {"A": sample("A", 1, 9.0), "C": sample("C", 41, 0.02), "D": sample("D", 7, 0.04)}
    out = lane.step(samples, Surfaces(0.01), 30_000.0, 2.0)
    assert out.command is not None
    assert out.command.lane == "C" and out.command.source_seq == 41 and out.command.t_s == 2.0
    assert out.votes["q"].used == ("C", "D")
    assert out.votes["q"].voted == pytest.approx(0.03)
    gain = config.laws.pitch.schedule.gain_at(30_000.0)
    assert out.command.surfaces.eta_rad == pytest.approx(0.01 - gain * 0.03)
    out = lane.step({"D": sample("D", 8, 0.04)}, Surfaces(), 30_000.0, 2.005)
    assert out.command is not None and out.command.source_seq == 41
    assert lane.step({}, Surfaces(), 30_000.0, 2.01).command is None


def test_event_is_frozen_and_serialisable() -> None:
    event = FccEvent(1.5, EventKind.LANE_FAILED, "B", "q", "hardover")
    assert event.to_dict() == {
        "t_s": 1.5,
        "kind": "lane_failed",
        "lane": "B",
        "signal": "q",
        "reason": "hardover",
    }
    with pytest.raises(AttributeError):
        event.lane = "C"  # type: ignore[misc]


def test_dual_dual_compares_commands_inside_each_pair() -> None:
    manager = manager_for(Architecture.DUAL_DUAL)
    dt = 0.005
    # The pairs differ from each other by more than the threshold (different sensors), which
    # is no failure; inside pair C/D the commands disagree, which disconnects that pair.
    commands = {
        "A": command("A", 0.1),
        "B": command("B", 0.1),
        "C": command("C", 2.0),
        "D": command("D", 4.0),
    }
    for k in range(3):
        out = manager.step(k * dt, dt, Surfaces(), commands, Surfaces())
    assert out.sas is SasState.ENGAGED
    assert [out.health[lane] for lane in "ABCD"] == [
        LaneHealth.HEALTHY,
        LaneHealth.HEALTHY,
        LaneHealth.FAILED,
        LaneHealth.FAILED,
    ]
    assert out.sas_contribution.eta_rad == pytest.approx(math.radians(0.1))


def test_reengage_after_a_passive_failure_once_the_lanes_agree() -> None:
    manager = manager_for(Architecture.DUPLEX, passive_hold_s=0.0)
    dt = 0.005
    split = {"A": command("A", 0.0), "B": command("B", 3.0)}
    agreed = {"A": command("A", 0.1), "B": command("B", 0.1)}
    t = 0.0
    while manager.sas is not SasState.MANUAL:
        manager.step(t, dt, Surfaces(), split, Surfaces())
        t += dt
    assert manager.engage(t)
    for _ in range(10):
        out = manager.step(t, dt, Surfaces(), agreed, Surfaces())
        t += dt
    assert out.sas is SasState.ENGAGED
    assert out.sas_contribution.eta_rad == pytest.approx(math.radians(0.1))
