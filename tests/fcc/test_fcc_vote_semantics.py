"""Exact semantics of the voters' and monitors' fast paths: ties, signed zeros, NaN, caching.

The hot paths avoid sorting and rebuilding; these pin down that they give the very values
(bit for bit) and verdicts of the plain definitions: ``sorted`` for the mid-value, ``max`` and
``min`` for the spread, counters that survive steps on which a lane is not compared.
"""

from __future__ import annotations

import itertools
import math
import struct

import pytest

from bench.fcc.config import MonitorConfig, OutputMonitorConfig, RedundancyConfig, RollLawConfig
from bench.fcc.lane_state import LaneHealth, LaneStateMachine
from bench.fcc.laws import LawOutput, RollRateDamper
from bench.fcc.monitors import Failure, MonitorReport, OutputMonitor, SensorMonitor
from bench.fcc.redundancy import RedundancyManager
from bench.fcc.voting import vote
from links.messages import SurfaceCommand
from plant.errors import ModelError
from plant.mechanism import LaneMechanism, LaneSum, mid_of_three, mid_value
from plant.state import Surfaces


def bits(value: float | None) -> bytes | None:
    """The IEEE bits of ``value``: tells 0.0 from -0.0 and one NaN from another."""
    return None if value is None else struct.pack("<d", value)


PAYLOAD_NAN = struct.unpack("<d", struct.pack("<Q", 0x7FF8_0000_0000_0001))[0]
SPECIAL = (0.0, -0.0, 1.0, -1.0, 2.5, math.inf, -math.inf, math.nan, -math.nan, PAYLOAD_NAN)
TRIPLES = list(itertools.product(SPECIAL, repeat=3))


def test_mid_value_of_three_is_the_element_the_stable_sort_puts_in_the_middle() -> None:
    for triple in TRIPLES:
        expected = bits(sorted(triple)[1])
        assert bits(mid_value(list(triple))) == expected, triple
        assert bits(mid_of_three(*triple)) == expected, triple


def test_vote_of_three_is_sorting_s_middle_and_the_builtins_spread() -> None:
    for a, b, c in TRIPLES:
        result = vote("q", {"A": a, "B": b, "C": c})
        assert bits(result.voted) == bits(sorted((a, b, c))[1]), (a, b, c)
        assert bits(result.spread) == bits(max([a, b, c]) - min([a, b, c])), (a, b, c)
        assert result.used == ("A", "B", "C")


def test_vote_keeps_the_offered_order_and_a_read_only_copy() -> None:
    values: dict[str, float | None] = {"C": 1.0, "A": 2.0, "B": None, "D": 4.0}
    result = vote("p", values, frozenset({"A"}))
    assert result.used == ("C", "D")
    assert result.voted == 2.5 and result.spread == 3.0
    values["C"] = 99.0
    assert list(result.values.items()) == [("C", 1.0), ("A", 2.0), ("B", None), ("D", 4.0)]
    with pytest.raises(TypeError):
        result.values["C"] = 0.0  # type: ignore[index]
    pair = vote("p", {"B": -0.0, "A": 0.0})
    assert bits(pair.spread) == bits(max(-0.0, 0.0) - min(-0.0, 0.0))


MONITOR = MonitorConfig(thresholds_rad_s={"p": 1.0, "q": 1.0, "r": 1.0}, persistence=5)


def q_only(q: dict[str, float | None]) -> dict[str, dict[str, float | None]]:
    same = {lane: (None if value is None else 0.0) for lane, value in q.items()}
    return {"p": same, "q": q, "r": same}


def test_a_deviation_count_survives_a_step_without_three_lanes() -> None:
    monitor = SensorMonitor(("A", "B", "C"), MONITOR)
    bad = {"A": 5.0, "B": 0.0, "C": 0.1}
    for count in (1, 2, 3):
        _, report = monitor.update(q_only(bad))
        assert [(s.lane, s.count) for s in report.suspects] == [("A", count)]
    # C silent for a step: A and B are compared as a pair, A's deviation count is left alone
    _, report = monitor.update(q_only({**bad, "C": None}))
    assert [(s.lane, s.signal, s.count) for s in report.suspects] == [
        ("C", "p", 1),
        ("C", "q", 1),
        ("A", "q", 1),
        ("B", "q", 1),
        ("C", "r", 1),
    ]
    _, report = monitor.update(q_only(bad))
    assert [(s.lane, s.count) for s in report.suspects] == [("A", 4)]
    _, report = monitor.update(q_only(bad))
    assert report.failures == (
        Failure("A", "q", "differs from the voted value by more than 1 for 5 consecutive steps"),
    )


def test_quiet_reports_follow_the_failed_lanes() -> None:
    monitor = SensorMonitor(("A", "B", "C"), MonitorConfig(MONITOR.thresholds_rad_s, 2))
    good = {"A": 0.0, "B": 0.1, "C": -0.1}
    assert monitor.update(q_only(good))[1] == MonitorReport()
    monitor.update(q_only({**good, "A": None}))
    _, report = monitor.update(q_only({**good, "A": None}))
    assert [failure.lane for failure in report.failures] == ["A"]
    votes, report = monitor.update(q_only(good))
    assert report == MonitorReport(failed=frozenset({"A"}))
    assert votes["q"].used == ("B", "C") and votes["q"].voted == pytest.approx(0.0)


def commands(**eta: float) -> dict[str, Surfaces | None]:
    return {lane: Surfaces(value) for lane, value in eta.items()}


def test_output_monitor_drops_excluded_lanes_from_vote_and_report() -> None:
    monitor = OutputMonitor([("A", "B", "C")], OutputMonitorConfig(persistence=3))
    assert monitor.update(commands(A=0.0, B=0.0, C=0.0)) == MonitorReport()
    monitor.exclude(["B"])
    assert monitor.update(commands(A=0.0, B=1.0, C=0.0)) == MonitorReport(failed=frozenset({"B"}))
    report = monitor.update(commands(A=0.0, B=0.0, C=1.0))
    assert [(s.lane, s.count) for s in report.suspects] == [("A", 1), ("C", 1)]
    assert report.failed == frozenset({"B"})


def test_health_snapshots_are_copies_that_follow_the_changes() -> None:
    machine = LaneStateMachine(("A", "B", "C"))
    before = machine.snapshot()
    assert machine.snapshot() == dict.fromkeys("ABC", LaneHealth.HEALTHY)
    machine.update(1.0, [], [Failure("B", "q", "hardover")])
    assert before["B"] is LaneHealth.HEALTHY
    assert machine.snapshot()["B"] is LaneHealth.FAILED
    assert machine.unfailed() == ("A", "C")
    manager = RedundancyManager(RedundancyConfig())
    sent = {lane: SurfaceCommand(lane, 0, 0.0, Surfaces()) for lane in "ABC"}
    first = manager.step(0.0, 0.005, Surfaces(), sent, Surfaces())
    silent = {**sent, "C": None}
    outputs = [manager.step(0.005 * k, 0.005, Surfaces(), silent, Surfaces()) for k in (1, 2)]
    assert first.health["C"] is LaneHealth.HEALTHY
    assert [out.health["C"] for out in outputs] == [LaneHealth.SUSPECT, LaneHealth.SUSPECT]


def test_mechanism_mid_value_keeps_the_signed_zero_the_sort_would() -> None:
    mechanism = LaneMechanism(LaneSum.MID_VALUE)
    lanes = {"A": Surfaces(0.0), "B": Surfaces(-0.0), "C": Surfaces(0.0)}
    mechanism.demand(Surfaces(), lanes, 0.01)
    assert bits(mechanism.sas_contribution.eta_rad) == bits(-0.0)
    average = LaneMechanism(LaneSum.AVERAGE)
    average.demand(Surfaces(), {"A": Surfaces(-0.0)}, 0.01)
    assert bits(average.sas_contribution.eta_rad) == bits(sum([-0.0]) / 1)
    for bad in (math.nan, math.inf, -math.inf, -1e-9):
        with pytest.raises(ModelError):
            mechanism.demand(Surfaces(), lanes, bad)
    mechanism.demand(Surfaces(), lanes, 0.0)


def test_the_authority_clip_is_min_of_max_bit_for_bit() -> None:
    authority = 0.5
    damper = RollRateDamper(RollLawConfig(gain_s=1.0, authority_rad=authority), 0.005)
    for rate, pilot in itertools.product(SPECIAL, (0.0, -0.0, 0.1)):
        sas = -1.0 * rate
        clipped = min(max(sas, -authority), authority)
        expected = LawOutput(pilot + clipped, clipped, clipped != sas)
        got = damper.update(rate, pilot)
        assert (bits(got.surface_rad), bits(got.sas_rad), got.saturated) == (
            bits(expected.surface_rad),
            bits(expected.sas_rad),
            expected.saturated,
        ), (rate, pilot)
