"""Fuzz: 12 000 random frames into a receiver; every reject counted under the right reason."""

from __future__ import annotations

import math
import random
import struct
from collections import Counter

import can

from links.can.idmap import IdMap, SignalSpec
from links.can.integrity import LaneReceiver

FRAMES = 12_000
LANE = "A"
SPECIAL_FLOATS = (math.nan, math.inf, -math.inf, 1e30, -1e30, 361.0, -91.0, 0.0)


def _payload(node: int, dtype: int, service: int, code: int, x: float) -> bytes:
    return struct.pack(">BBBB", node, dtype, service, code) + struct.pack(">f", x)


class _FrameSource:
    """Whole groups of frames (as a sender would send them) with faults injected, plus noise."""

    def __init__(self, rng: random.Random, id_map: IdMap) -> None:
        self.rng = rng
        self.id_map = id_map
        self.specs = id_map.lane_signals(LANE)
        self.groups = sorted({s.group for s in self.specs})
        self.group_code = dict.fromkeys(self.groups, 0)
        self.pending: list[can.Message] = []

    def next(self) -> can.Message:
        if not self.pending:
            self.pending = self._burst()
        return self.pending.pop(0)

    def _burst(self) -> list[can.Message]:
        rng = self.rng
        roll = rng.random()
        if roll < 0.15:  # pure noise: any 11-bit ID, any DLC, any bytes
            dlc = rng.randint(0, 8)
            return [
                can.Message(
                    arbitration_id=rng.randint(0, 0x7FF),
                    is_extended_id=False,
                    dlc=dlc,
                    data=bytes(rng.getrandbits(8) for _ in range(dlc)),
                )
            ]
        if roll < 0.17:
            return [
                can.Message(
                    arbitration_id=rng.randint(0, 0x1FFFFFFF),
                    is_extended_id=True,
                    dlc=8,
                    data=bytes(8),
                )
            ]
        if roll < 0.18:
            spec = rng.choice(self.specs)
            return [
                can.Message(
                    arbitration_id=spec.can_id, is_extended_id=False, is_remote_frame=True, dlc=8
                )
            ]
        group = rng.choice(self.groups)
        code_roll = rng.random()
        previous = self.group_code[group]
        if code_roll < 0.9:
            code = (previous + 1) % 256
        elif code_roll < 0.95:
            code = previous
        else:
            code = rng.randint(0, 255)
        self.group_code[group] = code
        service = rng.randint(0, 255)
        return [self._frame(spec, code, service) for spec in self.specs if spec.group == group]

    def _frame(self, spec: SignalSpec, code: int, service: int) -> can.Message:
        rng = self.rng
        node = self.id_map.lane(LANE).node_id(self.id_map.groups[spec.group].sender)
        if rng.random() < 0.02:
            node = rng.choice([n for n in range(256) if n != node])
        dtype = 2 if rng.random() > 0.02 else rng.randint(0, 255)
        if rng.random() < 0.02:
            code = rng.randint(0, 255)
        value_roll = rng.random()
        if value_roll < 0.9:
            x = rng.uniform(spec.minimum, spec.maximum)
        elif value_roll < 0.95:
            x = rng.choice(SPECIAL_FLOATS)
        else:  # arbitrary bit patterns: NaNs with payloads, denormals, huge values
            x = struct.unpack(">f", rng.getrandbits(32).to_bytes(4, "big"))[0]
        data = _payload(node, dtype, service, code, x)
        dlc = 8 if rng.random() > 0.02 else rng.randint(0, 7)
        return can.Message(
            arbitration_id=spec.can_id, is_extended_id=False, dlc=dlc, data=data[:dlc]
        )


class _ExpectedReason:
    """The spec's check order, written out independently of the receiver."""

    def __init__(self, id_map: IdMap) -> None:
        lane = id_map.lane(LANE)
        self.specs = {s.can_id: s for s in id_map.lane_signals(LANE)}
        self.nodes = {
            s.can_id: lane.node_id(id_map.groups[s.group].sender) for s in self.specs.values()
        }
        self.last: dict[int, int] = {}

    def __call__(self, frame: can.Message) -> str | None:
        spec = self.specs.get(frame.arbitration_id)
        if frame.is_extended_id or spec is None:
            return "unknown_id"
        if frame.is_remote_frame or frame.dlc != 8 or len(frame.data) != 8:
            return "wrong_dlc"
        if frame.data[1] != 2:
            return "wrong_data_type"
        if frame.data[0] != self.nodes[spec.can_id]:
            return "wrong_node"
        code = frame.data[3]
        last = self.last.get(spec.can_id)
        self.last[spec.can_id] = code
        if last is not None and code == last:
            return "code_repeat"
        if last is not None and code != (last + 1) % 256:
            return "code_gap"
        (x,) = struct.unpack(">f", bytes(frame.data[4:8]))
        if math.isnan(x) or math.isinf(x):
            return "non_finite"
        if not spec.minimum <= x <= spec.maximum:
            return "out_of_range"
        return None


def _delivered_values(receiver: LaneReceiver, now: float) -> list[tuple[str, float]]:
    """(field, SI value) of everything the receiver would deliver right now."""
    values: list[tuple[str, float]] = []
    sample = receiver.latest_ahrs(now)
    if sample is not None:
        for name in ("p", "q", "r", "ax", "ay", "az", "phi", "theta", "psi", "beta"):
            values.append((f"ahrs.{name}", getattr(sample, name)))
    command = receiver.latest_command(now)
    if command is not None:
        for name in ("eta_rad", "xi_rad", "zeta_rad"):
            values.append((f"surface_commands.{name}", getattr(command.surfaces, name)))
    positions = receiver.latest_surface_positions(now)
    if positions is not None:
        for name in ("eta_rad", "xi_rad", "zeta_rad"):
            values.append((f"surface_positions.{name}", getattr(positions, name)))
    pilot = receiver.latest_pilot_controls(now)
    if pilot is not None:
        for name in ("pitch", "roll", "yaw", "throttle"):
            values.append((f"pilot_controls.{name}", getattr(pilot, name)))
    return values


def test_fuzzed_frames_are_counted_by_reason_and_never_delivered(id_map: IdMap) -> None:
    rng = random.Random(20240601)
    receiver = LaneReceiver(id_map, LANE)
    expected_reason = _ExpectedReason(id_map)
    limits: dict[str, tuple[float, float]] = {}
    for spec in id_map.lane_signals(LANE):
        low, high = sorted((spec.minimum / spec.si_to_wire, spec.maximum / spec.si_to_wire))
        key = f"{spec.group}.{spec.field}"
        old = limits.get(key, (low, high))
        limits[key] = (max(low, old[0]), min(high, old[1]))
    expected: Counter[str] = Counter()
    source = _FrameSource(rng, id_map)
    accepted = 0
    checked: Counter[str] = Counter()
    for index in range(FRAMES):
        t = index * 1e-4
        frame = source.next()
        reason = expected_reason(frame)
        ok = receiver.feed(frame, t)
        assert ok == (reason is None), (index, reason, frame)
        if reason is None:
            accepted += 1
        else:
            expected[reason] += 1
        if index % 7 == 0:
            for key, value in _delivered_values(receiver, t):
                low, high = limits[key]
                checked[key.split(".")[0]] += 1
                assert math.isfinite(value)
                assert low * (1 + 1e-6) - 1e-9 <= value <= high * (1 + 1e-6) + 1e-9, (key, value)
    counters = receiver.counters()
    counters.pop("stale")
    assert counters == {reason: expected[reason] for reason in counters}
    assert receiver.accepted == accepted
    # every reason was exercised, so the test would notice a misfiled one
    assert all(count > 0 for count in counters.values()), counters
    assert accepted > 1000
    assert set(checked) == {s.group for s in id_map.lane_signals(LANE)}, checked


def test_the_batch_path_rejects_and_counts_exactly_as_frame_by_frame(id_map: IdMap) -> None:
    """``feed_batch`` (the rig's path: a bus's frames of a cycle at once) against ``feed``:
    the same fuzzed frames, in batches of 1-40, give the same counters, losses and values."""
    rng = random.Random(7)
    source = _FrameSource(random.Random(20240602), id_map)
    single = LaneReceiver(id_map, LANE)
    batched = LaneReceiver(id_map, LANE)
    t = 0.0
    fed = 0
    while fed < FRAMES:
        batch = [source.next() for _ in range(rng.randint(1, 40))]
        accepted = sum(single.feed(frame, t) for frame in batch)
        assert batched.feed_batch(batch, t) == accepted
        fed += len(batch)
        assert _delivered_values(batched, t) == _delivered_values(single, t)
        t += 1e-3
    assert batched.counters() == single.counters()
    assert all(count > 0 for reason, count in single.counters().items() if reason != "stale")
    assert (batched.accepted, batched.lost_frames) == (single.accepted, single.lost_frames)
