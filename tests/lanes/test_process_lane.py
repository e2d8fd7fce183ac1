"""One FCC lane process on zenoh CAN buses: it answers AHRS with traced commands, reports its
health on zenoh, and stops cleanly on SIGTERM, SIGKILL or its parent's death."""

from __future__ import annotations

import math
import signal
import time
from collections.abc import Iterator
from dataclasses import dataclass

import can
import pytest
from lane_support import level_sample, process_gone

from bench.lanes.parameters import ParameterSender
from bench.lanes.pilot import controls_from_surfaces
from bench.lanes.process_lane import health_name
from bench.lanes.report_codec import report_from_dict
from bench.lanes.supervisor import LaneLaunch, LaneStartError, LaneSupervisor
from bench.paths import configs_dir
from bench.scenario.loader import load_scenario
from links.can.canaerospace import LaneEncoder
from links.can.idmap import IdMap, load_id_map
from links.can.integrity import LaneReceiver
from links.can.latency import LatencyTracker
from links.messages import SurfaceCommand
from links.zenoh.monitor import MonitorMessage, MonitorSubscriber
from plant.aircraft import load_aircraft
from plant.state import Surfaces

SCENARIO = "triplex_process_lanes"
SUFFIX = "-lanetest"
LANES = ("A", "B", "C")
Q_RAD_S = math.radians(2.0)
PILOT = Surfaces(math.radians(1.5), 0.0, 0.0)


@pytest.fixture
def buses(endpoint: str) -> Iterator[dict[str, can.BusABC]]:
    """The bench side of the three lane buses; the first one is the zenoh hub."""
    opened: dict[str, can.BusABC] = {}
    try:
        for lane in LANES:
            opened[lane] = can.Bus(
                interface="zenoh", channel=f"hilbench-lane{lane}{SUFFIX}", endpoint=endpoint
            )
        yield opened
    finally:
        for bus in opened.values():
            bus.shutdown()


def _id_map() -> IdMap:
    """The map the lane flies on: its scenario's aircraft (combat_book) has no collective."""
    return load_id_map(configs_dir() / "can" / "canaerospace.toml").with_collective(False)


def _fly(
    buses: dict[str, can.BusABC], seconds: float, tracker: LatencyTracker, receiver: LaneReceiver
) -> int:
    """Send AHRS (all lanes) and pilot controls (lane B) at 200 Hz; read lane B's commands."""
    id_map = _id_map()
    encoders = {lane: LaneEncoder(id_map, lane) for lane in LANES}
    controls = controls_from_surfaces(
        PILOT, load_aircraft("combat_book", configs_dir() / "aircraft")
    )
    start = time.monotonic()
    seq = 0
    while time.monotonic() - start < seconds:
        now = time.monotonic()
        for lane in LANES:
            tracker.note_sample_sent(lane, seq, now)
            for frame in encoders[lane].encode_ahrs(level_sample(lane, seq, Q_RAD_S), now):
                buses[lane].send(frame)
        for frame in encoders["B"].encode_pilot_controls(controls, now):
            buses["B"].send(frame)
        seq += 1
        # wait for lane B's commands until the next sample is due: arrivals are stamped as
        # they come, not at the next send
        next_send = start + seq * 0.005
        while (remaining := next_send - time.monotonic()) > 0.0:
            message = buses["B"].recv(remaining)
            if message is not None:
                receiver.feed(message, time.monotonic())
    return seq


WAIT_LIMIT_S = 30.0
"""Upper bound of every wait on the lane: reached only when the behaviour is broken (a busy
or slow host slows the lane and the test's loop alike, never by this much)."""


def _fly_until_answered(
    buses: dict[str, can.BusABC],
    answers: int,
    tracker: LatencyTracker,
    receiver: LaneReceiver,
    limit_s: float = WAIT_LIMIT_S,
) -> int:
    """Fly in 0.1 s steps until lane B answered ``answers`` more samples (or ``limit_s``
    passed: a busy machine slows the lane and this loop alike); returns how many it did."""
    before = tracker.stats("B").n
    deadline = time.monotonic() + limit_s
    while tracker.stats("B").n - before < answers and time.monotonic() < deadline:
        _fly(buses, 0.1, tracker, receiver)
    return tracker.stats("B").n - before


def _fly_until_commanded(
    buses: dict[str, can.BusABC],
    eta_rad: float,
    tracker: LatencyTracker,
    receiver: LaneReceiver,
    limit_s: float = WAIT_LIMIT_S,
) -> SurfaceCommand | None:
    """Fly in 0.1 s steps until lane B's latest command (fresh: the lane may lag behind the
    samples on a busy host, and a command older than 0.1 s is stale) asks for ``eta_rad``, or
    ``limit_s`` passed; returns the last fresh command seen (None if there was none)."""
    seen: SurfaceCommand | None = None
    deadline = time.monotonic() + limit_s
    while time.monotonic() < deadline:
        _fly(buses, 0.1, tracker, receiver)
        command = receiver.latest_command(time.monotonic())
        if command is not None:
            seen = command
            if command.surfaces.eta_rad == pytest.approx(eta_rad, abs=1e-6):
                break
    return seen


@dataclass
class LaneB:
    """Lane B running as a process, its health on zenoh, and our reading of its commands."""

    supervisor: LaneSupervisor
    health: MonitorSubscriber
    tracker: LatencyTracker
    receiver: LaneReceiver


@pytest.fixture
def lane_b(endpoint: str) -> Iterator[LaneB]:
    """Lane B started (READY) on the test buses, with a health subscriber."""
    id_map = _id_map()
    tracker = LatencyTracker()
    with (
        MonitorSubscriber(endpoint, run="lanetest") as health,
        LaneSupervisor(
            [LaneLaunch("B")],
            scenario=SCENARIO,
            run="lanetest",
            endpoint=endpoint,
            channel_suffix=SUFFIX,
        ) as supervisor,
    ):
        supervisor.start()
        yield LaneB(supervisor, health, tracker, LaneReceiver(id_map, "B", latency=tracker))


def test_lane_answers_with_traced_commands_and_reports_health(
    buses: dict[str, can.BusABC], lane_b: LaneB
) -> None:
    supervisor, tracker, receiver = lane_b.supervisor, lane_b.tracker, lane_b.receiver
    pid = supervisor.pids()["B"]
    assert _fly_until_answered(buses, 51, tracker, receiver) > 50  # traced to our samples
    # eta = pilot - G_q q with G_q = 0.12 deg per deg/s (the scenario's gain)
    expected = PILOT.eta_rad - 0.12 * Q_RAD_S
    command = _fly_until_commanded(buses, expected, tracker, receiver)
    assert command is not None
    assert command.surfaces.eta_rad == pytest.approx(expected, abs=1e-6)
    assert 0.0 < tracker.stats("B").p50_s < 0.1
    message = lane_b.health.wait_for(
        lambda m: m.name == health_name("B") and m.payload.get("report") is not None,
        WAIT_LIMIT_S,
    )
    assert message is not None
    assert message.payload["pid"] == pid
    report = report_from_dict(message.payload["report"])
    assert report.failed == frozenset()
    supervisor.close()
    assert supervisor.returncodes()["B"] == 0  # SIGTERM: a clean exit
    assert process_gone(pid)


def test_parameter_changes_reach_the_lane_and_bad_ones_are_counted(
    endpoint: str, buses: dict[str, can.BusABC], lane_b: LaneB
) -> None:
    tracker, receiver = lane_b.tracker, lane_b.receiver
    with ParameterSender(endpoint, "lanetest") as sender:
        # the lane flies on the scenario's gain first (its first commands may take a while on
        # a busy host: wait for them rather than for a fixed time)
        before = _fly_until_commanded(buses, PILOT.eta_rad - 0.12 * Q_RAD_S, tracker, receiver)
        assert before is not None
        assert before.surfaces.eta_rad == pytest.approx(PILOT.eta_rad - 0.12 * Q_RAD_S, abs=1e-6)
        sender.send("SAS_Q_GAIN1", 0.3)
        sender.send("SAS_Q_GAIN1", 99.0)  # beyond the gearing limit: refused by the lane
        sender.send("NO_SUCH_PARAM", 1.0)  # refused
        sender.publish_raw(b"not json")  # malformed: counted, dropped
        expected = PILOT.eta_rad - 0.3 * Q_RAD_S  # the change applied, the refused one not
        command = _fly_until_commanded(buses, expected, tracker, receiver)
    assert command is not None
    assert command.surfaces.eta_rad == pytest.approx(expected, abs=1e-6)

    def counted(m: MonitorMessage) -> bool:
        # the lane counts the refusals at its steps, the malformed message as it arrives, and
        # reports its counters every 20 cycles: wait for a report after all four
        params = m.payload.get("params") or {}
        return (
            m.name == health_name("B") and params.get("refused") == 2 and params.get("invalid") == 1
        )

    message = lane_b.health.wait_for(counted, WAIT_LIMIT_S)
    assert message is not None
    assert message.payload["params"] == {"applied": 1, "refused": 2, "invalid": 1}
    assert message.payload["gains"]["SAS_Q_GAIN1"] == pytest.approx(0.3)


def test_sigstop_silences_the_lane_and_sigcont_resumes_without_a_burst(
    buses: dict[str, can.BusABC], lane_b: LaneB
) -> None:
    supervisor, tracker, receiver = lane_b.supervisor, lane_b.tracker, lane_b.receiver
    assert _fly_until_answered(buses, 30, tracker, receiver) >= 30  # it answers
    supervisor.hang("B")
    stopped_at = time.monotonic()
    # commands already in flight still land (later on a busy host, where this side reads
    # late): wait for a 0.3 s window with nothing new, which a lane that keeps sending
    # never gives
    deadline = stopped_at + WAIT_LIMIT_S
    settled = tracker.stats("B").n
    while True:
        _fly(buses, 0.3, tracker, receiver)
        if tracker.stats("B").n == settled or time.monotonic() > deadline:
            break
        settled = tracker.stats("B").n
    _fly(buses, 0.5, tracker, receiver)
    during = tracker.stats("B").n - settled
    assert supervisor.alive("B") and supervisor.stopped("B")
    assert during == 0  # a stopped lane sends nothing new
    stopped_s = time.monotonic() - stopped_at
    supervisor.resume("B")
    assert _fly_until_answered(buses, 30, tracker, receiver) >= 30  # it answers again
    assert receiver.counters()["code_repeat"] == 0

    # the periods of the (at least 0.8 s) it was stopped were skipped, not caught up in a
    # burst: the lane's gap from its last step before SIGSTOP to its first after SIGCONT
    # spans stopped_s, so all its periods but the two at its ends count as skipped
    stopped_periods = stopped_s * load_scenario(SCENARIO).rates.fcc_hz - 2

    def skipped_them(m: MonitorMessage) -> bool:
        return m.name == health_name("B") and m.payload.get("skipped", 0) >= stopped_periods

    assert lane_b.health.wait_for(skipped_them, WAIT_LIMIT_S) is not None


def test_sigkill_and_parent_death_leave_no_process(
    endpoint: str, buses: dict[str, can.BusABC]
) -> None:
    with LaneSupervisor(
        [LaneLaunch("A"), LaneLaunch("C")],
        scenario=SCENARIO,
        run="lanetest",
        endpoint=endpoint,
        channel_suffix=SUFFIX,
    ) as supervisor:
        supervisor.start()
        pids = supervisor.pids()
        supervisor.kill("A")
        assert not supervisor.alive("A")
        assert supervisor.returncodes()["A"] == -signal.SIGKILL
        assert supervisor.alive("C")
    assert all(process_gone(pid) for pid in pids.values())


def test_a_lane_that_cannot_start_is_named_with_its_stderr(endpoint: str) -> None:
    supervisor = LaneSupervisor(
        [LaneLaunch("Q")], scenario=SCENARIO, run="lanetest", endpoint=endpoint
    )
    with pytest.raises(LaneStartError, match=r"(?s)lane Q .*no lane 'Q'"):
        supervisor.start()
    supervisor.close()
