"""When a lane process steps: on its inputs' arrival, after a grace for a silent sensor, or on
its watchdog; never sooner than its own clock allows. Real ``LaneProcess`` objects on
python-can ``virtual`` buses (no zenoh, no subprocess), so the timing is the lane's alone."""

from __future__ import annotations

import itertools
import os
from collections.abc import Iterator

import can
import pytest
from lane_support import level_sample

from bench.clock import SimClock, WallClock
from bench.lanes.process_lane import (
    EARLIEST_STEP_PERIODS,
    INPUT_GRACE_PERIODS,
    WATCHDOG_PERIODS,
    LaneProcess,
    LaneProcessOptions,
    _StopFlag,
)
from bench.paths import configs_dir
from links.can.canaerospace import LaneEncoder
from links.can.idmap import load_id_map

LANES = ("A", "B", "C")
_channels = itertools.count()


@pytest.fixture
def rig() -> Iterator[tuple[LaneProcess, dict[str, can.BusABC]]]:
    """Lane B of the process-lane scenario on virtual buses, and the sender side of them."""
    lane = LaneProcess(LaneProcessOptions(lane="B", scenario="triplex_process_lanes"))
    run = next(_channels)
    senders: dict[str, can.BusABC] = {}
    for name in LANES:
        channel = f"hilbench-trigger-{os.getpid()}-{run}-{name}"
        lane.buses[name] = can.Bus(interface="virtual", channel=channel)
        senders[name] = can.Bus(interface="virtual", channel=channel)
    yield lane, senders
    lane.close()
    for bus in senders.values():
        bus.shutdown()


def _send(senders: dict[str, can.BusABC], lanes: tuple[str, ...], seq: int) -> None:
    id_map = load_id_map(configs_dir() / "can" / "canaerospace.toml")
    for name in lanes:
        sample = level_sample(name, seq)
        encoder = LaneEncoder(id_map, name)
        for frame in encoder.encode_ahrs(sample, 0.0):
            senders[name].send(frame)


def _stepped_on_sample_7(lane: LaneProcess, senders: dict[str, can.BusABC]) -> WallClock:
    """Every lane's sample 7 sent and stepped on (so none of it is fresh); the wall clock."""
    clock = WallClock()
    _send(senders, LANES, seq=7)
    lane.step(clock.now())
    return clock


def test_complete_inputs_trigger_the_step_at_once(
    rig: tuple[LaneProcess, dict[str, can.BusABC]],
) -> None:
    lane, senders = rig
    clock = SimClock(start_s=1.0)  # time stands still: only arrivals can end the wait
    _send(senders, LANES, seq=7)
    due = lane._wait_until_due(clock, 1.0 - lane.period_s, _StopFlag(), os.getppid())
    assert due == 1.0


def test_a_step_is_never_sooner_than_its_clock_allows(
    rig: tuple[LaneProcess, dict[str, can.BusABC]],
) -> None:
    lane, senders = rig
    clock = SimClock(start_s=1.0)
    _send(senders, LANES, seq=7)
    due = lane._wait_until_due(clock, 1.0, _StopFlag(), os.getppid())  # it just stepped
    assert due == pytest.approx(1.0 + EARLIEST_STEP_PERIODS * lane.period_s)
    assert clock.now() == due


def test_samples_already_stepped_on_do_not_trigger_and_the_watchdog_does(
    rig: tuple[LaneProcess, dict[str, can.BusABC]],
) -> None:
    lane, senders = rig
    clock = _stepped_on_sample_7(lane, senders)
    last = clock.now()
    due = lane._wait_until_due(clock, last, _StopFlag(), os.getppid())
    assert due == pytest.approx(last + WATCHDOG_PERIODS * lane.period_s)
    assert clock.now() >= due


def test_a_silent_sensor_holds_the_step_up_only_for_the_grace(
    rig: tuple[LaneProcess, dict[str, can.BusABC]],
) -> None:
    lane, senders = rig
    clock = _stepped_on_sample_7(lane, senders)
    _send(senders, ("A", "B"), seq=8)  # lane C's sensor says nothing
    start = clock.now()
    due = lane._wait_until_due(clock, start - lane.period_s, _StopFlag(), os.getppid())
    waited = due - start
    assert INPUT_GRACE_PERIODS * lane.period_s <= waited < WATCHDOG_PERIODS * lane.period_s / 2
