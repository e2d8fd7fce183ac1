"""Back-to-back on python-can's ``virtual`` interface: encoder -> real bus -> receiver."""

from __future__ import annotations

import copy
import math
import random

import can
import pytest
from can_values import angle_error, at, random_command, random_pilot, random_sample, random_surfaces
from msgspec.structs import replace

from links.can.bus import BusConfig, LaneBuses, lane_bus_configs
from links.can.canaerospace import CanFrame, LaneEncoder
from links.can.idmap import IdMap
from links.can.integrity import LaneReceiver
from links.can.latency import LatencyTracker
from plant.kinematics import quaternion_from_euler
from plant.state import AhrsSample

FLOAT32_REL = 2.0**-23
AHRS_FIELDS = ("p", "q", "r", "ax", "ay", "az", "phi", "theta", "beta")


def _pair(prefix: str, lane: str = "A") -> LaneBuses:
    """Two virtual buses on one channel: index 'tx' sends, 'rx' receives."""
    config = BusConfig(interface="virtual", channel=f"{prefix}{lane}")
    return LaneBuses({"tx": config, "rx": config})


def _send(bus: can.BusABC, frames: list[can.Message]) -> None:
    for frame in frames:
        bus.send(frame)


def _assert_float32_close(got: float, want: float) -> None:
    assert math.isclose(got, want, rel_tol=FLOAT32_REL, abs_tol=1e-300), (got, want)


def _assert_sample_matches(got: AhrsSample, want: AhrsSample) -> None:
    for name in AHRS_FIELDS:
        _assert_float32_close(getattr(got, name), getattr(want, name))
    assert angle_error(got.psi, want.psi) <= 2 * math.pi * FLOAT32_REL
    assert 0.0 <= got.psi <= 2 * math.pi
    expected_q = quaternion_from_euler(want.phi, want.theta, want.psi)
    assert got.quaternion is not None
    sign = 1.0 if sum(a * b for a, b in zip(got.quaternion, expected_q, strict=True)) > 0 else -1.0
    for a, b in zip(got.quaternion, expected_q, strict=True):
        assert abs(a - sign * b) < 1e-6


def test_every_ahrs_signal_round_trips_and_codes_roll_over(
    id_map: IdMap, channel_prefix: str
) -> None:
    rng = random.Random(1)
    encoder = LaneEncoder(id_map, "A")
    receiver = LaneReceiver(id_map, "A")
    with _pair(channel_prefix) as buses:
        for seq in range(600):  # codes wrap 255 -> 0 twice
            sample = random_sample(rng, "A", seq)
            _send(buses.bus("tx"), encoder.encode_ahrs(sample, timestamp=seq * 0.005))
            assert receiver.drain(buses.bus("rx"), clock=at(seq * 0.005)) == 10
            got = receiver.latest_ahrs(now=seq * 0.005)
            assert got is not None
            assert got.seq == seq
            assert got.lane == "A"
            _assert_sample_matches(got, sample)
    assert receiver.accepted == 6000
    assert sum(receiver.counters().values()) == 0
    assert receiver.lost_frames == 0
    assert receiver.last_code(300) == 599 % 256


def test_a_receiver_asked_not_to_rebuild_quaternions_gives_the_same_samples_without(
    id_map: IdMap,
) -> None:
    rng = random.Random(3)
    encoder = LaneEncoder(id_map, "A")
    full, lean = LaneReceiver(id_map, "A"), LaneReceiver(id_map, "A", quaternions=False)
    for seq in range(5):
        frames = encoder.encode_ahrs(random_sample(rng, "A", seq), timestamp=seq * 0.005)
        assert full.feed_batch(frames, seq * 0.005) == lean.feed_batch(frames, seq * 0.005) == 10
        with_q, without_q = full.latest_ahrs(seq * 0.005), lean.latest_ahrs(seq * 0.005)
        assert with_q is not None and without_q is not None
        assert with_q.quaternion is not None and without_q.quaternion is None
        assert replace(without_q, quaternion=with_q.quaternion) == with_q


def test_raw_message_codes_wrap_from_255_to_0(id_map: IdMap) -> None:
    encoder = LaneEncoder(id_map, "B")
    rng = random.Random(2)
    codes = []
    for seq in range(254, 259):
        frames = encoder.encode_ahrs(random_sample(rng, "B", seq))
        assert {f.data[3] for f in frames} == {seq % 256}
        assert {f.data[0] for f in frames} == {id_map.lane("B").bench_node_id}
        assert {f.data[1] for f in frames} == {2}
        codes.append(frames[0].data[3])
    assert codes == [254, 255, 0, 1, 2]
    commands = [encoder.encode_command(random_command(rng, "B", 1000 + n))[0] for n in range(258)]
    assert [c.data[3] for c in commands[254:258]] == [254, 255, 0, 1]
    assert commands[5].data[2] == (1000 + 5) % 256


def test_commands_positions_and_pilot_round_trip(id_map: IdMap, channel_prefix: str) -> None:
    rng = random.Random(3)
    bench = LaneEncoder(id_map, "C")
    fcc = LaneEncoder(id_map, "C")
    tracker = LatencyTracker()
    receiver = LaneReceiver(id_map, "C", latency=tracker)
    with _pair(channel_prefix, "C") as buses:
        for step in range(300):
            t = step * 0.005
            command = random_command(rng, "C", source_seq=step)
            surfaces = random_surfaces(rng)
            pilot = random_pilot(rng)
            tracker.note_sample_sent("C", step, t)
            _send(buses.bus("tx"), fcc.encode_command(command))
            _send(buses.bus("tx"), bench.encode_surface_positions(surfaces))
            _send(buses.bus("tx"), bench.encode_pilot_controls(pilot))
            receiver.drain(buses.bus("rx"), clock=at(t + 0.002))
            got = receiver.latest_command(t + 0.002)
            assert got is not None
            assert got.source_seq == step
            for name in ("eta_rad", "xi_rad", "zeta_rad", "collective_rad"):
                _assert_float32_close(getattr(got.surfaces, name), getattr(command.surfaces, name))
            position = receiver.latest_surface_positions(t + 0.002)
            assert position is not None
            for name in ("eta_rad", "xi_rad", "zeta_rad"):
                _assert_float32_close(getattr(position, name), getattr(surfaces, name))
            controls = receiver.latest_pilot_controls(t + 0.002)
            assert controls is not None
            for name in ("pitch", "roll", "yaw", "throttle", "collective"):
                _assert_float32_close(getattr(controls, name), getattr(pilot, name))
    assert sum(receiver.counters().values()) == 0
    stats = tracker.stats("C")
    assert stats.n == 300
    assert stats.p50_s == pytest.approx(0.002, abs=1e-9)


def test_three_lanes_on_three_buses_are_isolated(id_map: IdMap, channel_prefix: str) -> None:
    rng = random.Random(4)
    configs = lane_bus_configs(id_map)
    tx = LaneBuses(
        {lane: BusConfig(channel=f"{channel_prefix}{c.channel}") for lane, c in configs.items()}
    )
    rx = LaneBuses(
        {lane: BusConfig(channel=f"{channel_prefix}{c.channel}") for lane, c in configs.items()}
    )
    with tx, rx:
        sent = {}
        for lane in ("A", "B", "C"):
            sent[lane] = random_sample(rng, lane, seq=7)
            _send(tx.bus(lane), LaneEncoder(id_map, lane).encode_ahrs(sent[lane]))
        for lane in ("A", "B", "C"):
            receiver = LaneReceiver(id_map, lane)
            frames = receiver.drain(rx.bus(lane), clock=at(0.0))
            assert frames == 10
            got = receiver.latest_ahrs(0.0)
            assert got is not None
            _assert_sample_matches(got, sent[lane])
            assert sum(receiver.counters().values()) == 0


def test_foreign_lane_frames_are_rejected_not_delivered(id_map: IdMap) -> None:
    rng = random.Random(5)
    receiver = LaneReceiver(id_map, "A")
    for frame in LaneEncoder(id_map, "B").encode_ahrs(random_sample(rng, "B", 0)):
        receiver.feed(frame, 0.0)
    for frame in LaneEncoder(id_map, "B").encode_command(random_command(rng, "B", 0)):
        receiver.feed(frame, 0.0)
    assert receiver.counters()["wrong_node"] == 10
    assert receiver.counters()["unknown_id"] == 4  # lane B's eta, xi, zeta and collective
    assert receiver.latest_ahrs(0.0) is None


def test_a_dlc_of_eight_over_other_data_is_the_dlcs_reject(id_map: IdMap) -> None:
    receiver = LaneReceiver(id_map, "A")
    good = LaneEncoder(id_map, "A").encode_ahrs(random_sample(random.Random(7), "A", 0))[0]
    for data in (bytes(good.data[:3]), bytes(good.data) + b"\x00" * 4, b""):
        frame = can.Message(
            arbitration_id=good.arbitration_id, is_extended_id=False, dlc=8, data=data, check=False
        )
        assert frame.dlc == 8 and len(frame.data) != 8
        assert not receiver.feed(frame, 0.0)
    assert receiver.counters()["wrong_dlc"] == 3
    assert receiver.feed(good, 0.0)  # nothing of those frames was taken for this ID's code


def test_stale_values_are_withheld_and_counted_once(id_map: IdMap) -> None:
    rng = random.Random(6)
    receiver = LaneReceiver(id_map, "A", stale_after_s=0.05)
    for frame in LaneEncoder(id_map, "A").encode_ahrs(random_sample(rng, "A", 0)):
        receiver.feed(frame, 1.0)
    assert receiver.latest_ahrs(1.04) is not None
    assert receiver.latest_ahrs(1.06) is None
    assert receiver.latest_ahrs(1.07) is None
    assert receiver.counters()["stale"] == 1


def test_gap_is_counted_with_its_size_and_resynchronises(id_map: IdMap) -> None:
    rng = random.Random(7)
    encoder = LaneEncoder(id_map, "A")
    receiver = LaneReceiver(id_map, "A")
    delivered = []
    for seq in (0, 1, 5, 6, 7):  # samples 2..4 lost
        for frame in encoder.encode_ahrs(random_sample(rng, "A", seq)):
            receiver.feed(frame, seq * 0.005)
        got = receiver.latest_ahrs(seq * 0.005)
        delivered.append(None if got is None else got.seq)
    assert receiver.counters()["code_gap"] == 10
    assert receiver.lost_frames == 30
    assert delivered == [0, 1, 1, 6, 7]


def test_a_frame_copy_is_an_independent_message_with_every_field() -> None:
    frame = CanFrame(
        timestamp=12.5,
        arbitration_id=303,
        is_extended_id=False,
        dlc=8,
        data=bytes(range(8)),
        channel="hilbench-A",
        is_rx=True,
    )
    copied = copy.deepcopy(frame)
    assert type(copied) is can.Message
    # every field python-can's Message has, so a field added upstream is noticed here
    for name in can.Message.__slots__:
        if name != "__weakref__":
            assert getattr(copied, name) == getattr(frame, name), name
    copied.data[0] = 0xFF
    assert frame.data[0] == 0
    assert copied.timestamp == frame.timestamp


def test_copied_frames_cross_the_virtual_bus_unchanged(id_map: IdMap, channel_prefix: str) -> None:
    encoder = LaneEncoder(id_map, "A")
    frames = encoder.encode_ahrs(random_sample(random.Random(5), "A", 7), timestamp=1.0)
    with _pair(channel_prefix) as buses:
        _send(buses.bus("tx"), frames)
        received = [buses.bus("rx").recv(1.0) for _ in frames]
    for sent, got in zip(frames, received, strict=True):
        assert got is not None and got is not sent
        assert got.equals(sent, timestamp_delta=None, check_channel=False)
        assert got.is_rx
