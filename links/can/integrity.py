"""Receive side of one lane's bus: validate every frame, count rejects, deliver whole values.

Checks run in this order and the first failing one names the reject reason (counter key):

1. ``unknown_id``: the ID is not on this lane's bus in the ID map (also extended IDs and
   error frames).
2. ``wrong_dlc``: DLC or data length is not 8 (remote frames included).
3. ``wrong_data_type``: byte 1 is not FLOAT (2).
4. ``wrong_node``: byte 0 is not the node-ID of the ID's sender on this lane.
5. ``code_repeat`` / ``code_gap``: the message code is not the previous code of this ID plus
   one (mod 256). The receiver then resynchronises on the new code, so after a loss the frame
   that reveals the gap is rejected and the next in-sequence frame is accepted again. The
   number of frames missing in gaps is summed in :attr:`LaneReceiver.lost_frames`.
6. ``non_finite``: the float is NaN or infinite.
7. ``out_of_range``: outside the ID map's inclusive ``min``..``max`` (wire units).

``stale`` is not about a frame: a group's latest value older than its ``stale_after_s`` is no
longer delivered, and each such episode counts once.

Accepted frames are assembled per group: a group value (AHRS sample, surface command, ...) is
delivered once every signal of the group has arrived valid with the same key (message code
for AHRS, positions and pilot controls; service code, i.e. the source sample, for commands).
So a consumer only ever sees whole, validated values.
"""

from __future__ import annotations

import struct
import time
from collections.abc import Callable, Iterable
from typing import Final

import can
import msgspec

from links.can.canaerospace import CODE_MODULUS, DATA_TYPE_FLOAT, FRAME
from links.can.idmap import GROUP_FIELDS, IdMap
from links.can.latency import LatencyTracker
from links.can.pilot_controls import PilotControls
from links.errors import LinkConfigurationError
from links.messages import SurfaceCommand
from plant.kinematics import quaternion_from_euler
from plant.state import AhrsSample, Surfaces

REJECT_REASONS: Final = (
    "unknown_id",
    "wrong_dlc",
    "wrong_data_type",
    "wrong_node",
    "code_gap",
    "code_repeat",
    "stale",
    "non_finite",
    "out_of_range",
)
"""Every reject counter key, in check order (``stale`` is time based)."""

_FRAME_DLC: Final = 8
_UNPACK: Final = FRAME.unpack


class _Group:
    """Assembly state and latest delivered value of one group."""

    __slots__ = (
        "count",
        "field_positions",
        "generation",
        "key",
        "key_is_service",
        "latest",
        "latest_t",
        "name",
        "size",
        "stale_after_s",
        "stale_counted",
        "stamps",
        "unwrapped",
        "values",
    )

    def __init__(
        self, name: str, fields: list[str], stale_after_s: float, key_is_service: bool
    ) -> None:
        self.name = name
        self.size = len(fields)
        self.field_positions = tuple(fields.index(f) for f in GROUP_FIELDS[name] if f in fields)
        self.stale_after_s = stale_after_s
        self.key_is_service = key_is_service
        self.stamps = [-1] * self.size
        self.values = [0.0] * self.size
        self.generation = 0
        self.count = 0
        self.key = -1
        self.latest: object | None = None
        self.latest_t = 0.0
        self.stale_counted = False
        self.unwrapped: int | None = None

    def unwrap(self, key: int, allow_same: bool) -> int:
        """Extend an 8-bit key into a count that never decreases (first key taken as is)."""
        if self.unwrapped is None:
            self.unwrapped = key
        else:
            step = (key - self.unwrapped) % CODE_MODULUS
            self.unwrapped += step if step or allow_same else CODE_MODULUS
        return self.unwrapped


_SlotCheck = tuple[int, int, float, float, float, _Group, int]
"""One ID of a lane's bus: its slot (for its last code), the sender's node-ID, the inclusive
range (wire units), the wire-to-SI factor, its group and its position in the group."""


class ReceiverSnapshot(msgspec.Struct, frozen=True):
    """What the monitor shows for one bus."""

    bus: str
    lane: str
    accepted: int
    lost_frames: int
    rejected: dict[str, int]


class LaneReceiver:
    """Validates the frames of one lane's bus and keeps the latest valid value per group.

    ``feed`` takes frames with the caller's monotonic (or simulated) receive time; ``latest_*``
    take the current time of the same clock to judge staleness. If ``latency`` is given, each
    completed surface command is reported to it with its source code and receive time. An
    AHRS sample's quaternion is rebuilt from its Euler angles, unless ``quaternions=False``
    (a consumer that flies on the angles; the sample's ``quaternion`` is then ``None``).
    """

    def __init__(
        self,
        id_map: IdMap,
        lane: str,
        *,
        bus_name: str | None = None,
        latency: LatencyTracker | None = None,
        stale_after_s: float | None = None,
        quaternions: bool = True,
    ) -> None:
        lane_spec = id_map.lane(lane)
        self._quaternions = quaternions
        self.lane = lane
        self.bus_name = bus_name if bus_name is not None else id_map.bus.channels[lane]
        self._latency = latency
        self._counts = dict.fromkeys(REJECT_REASONS, 0)
        self._accepted = 0
        self._lost = 0
        self._groups: dict[str, _Group] = {}
        signals = id_map.lane_signals(lane)
        self._slot_of = {spec.can_id: index for index, spec in enumerate(signals)}
        self._last_code = [-1] * len(signals)
        self._checks: dict[int, _SlotCheck] = {}
        """Per ID, what ``feed_batch`` checks a frame against and files it with, in one
        lookup."""
        members: dict[str, int] = {}
        for slot, spec in enumerate(signals):
            group = self._groups.get(spec.group)
            if group is None:
                fields = [s.field for s in signals if s.group == spec.group]
                age = stale_after_s or id_map.groups[spec.group].stale_after_s
                group = _Group(spec.group, fields, age, spec.group == "surface_commands")
                self._groups[spec.group] = group
            position = members[spec.group] = members.get(spec.group, -1) + 1
            self._checks[spec.can_id] = (
                slot,
                lane_spec.node_id(id_map.groups[spec.group].sender),
                spec.minimum,
                spec.maximum,
                1.0 / spec.si_to_wire,
                group,
                position,
            )

    @property
    def accepted(self) -> int:
        """Frames that passed every check."""
        return self._accepted

    @property
    def lost_frames(self) -> int:
        """Frames missing according to the rolling codes (sum of gap sizes)."""
        return self._lost

    def counters(self) -> dict[str, int]:
        """Reject counts per reason (a copy, every key of ``REJECT_REASONS`` present)."""
        return dict(self._counts)

    def snapshot(self) -> ReceiverSnapshot:
        """Counters of this bus for the monitor."""
        return ReceiverSnapshot(
            bus=self.bus_name,
            lane=self.lane,
            accepted=self._accepted,
            lost_frames=self._lost,
            rejected=self.counters(),
        )

    def last_code(self, can_id: int) -> int | None:
        """The last message code seen on ``can_id`` (after the format checks), if any."""
        slot = self._slot_of.get(can_id)
        if slot is None or self._last_code[slot] < 0:
            return None
        return self._last_code[slot]

    def feed(self, message: can.Message, t: float) -> bool:
        """Check one frame received at time ``t``; True if accepted. Never raises on bad data."""
        return self.feed_batch((message,), t) == 1

    def feed_batch(self, messages: Iterable[can.Message], t: float) -> int:
        """Check frames received together at time ``t``, in order; returns how many were
        accepted. Never raises on bad data.

        One call per batch (a bus's frames of one cycle) with the lookups done once: the same
        checks as frame by frame, at a fraction of the calls.
        """
        checks = self._checks.get
        last_codes = self._last_code
        counts = self._counts
        accepted = 0
        for message in messages:
            check = checks(message.arbitration_id)
            if check is None or message.is_extended_id or message.is_error_frame:
                counts["unknown_id"] += 1
                continue
            if message.dlc != _FRAME_DLC or message.is_remote_frame:
                counts["wrong_dlc"] += 1
                continue
            try:  # unpacks exactly 8 bytes: any other length of data is the DLC's reject too
                node, data_type, service, code, value = _UNPACK(message.data)
            except struct.error:
                counts["wrong_dlc"] += 1
                continue
            slot, sender_node, low, high, to_si, group, position = check
            if data_type != DATA_TYPE_FLOAT:
                counts["wrong_data_type"] += 1
                continue
            if node != sender_node:
                counts["wrong_node"] += 1
                continue
            last = last_codes[slot]
            last_codes[slot] = code
            if last >= 0 and code != (last + 1) % CODE_MODULUS:
                if code == last:
                    counts["code_repeat"] += 1
                    continue
                self._lost += (code - last - 1) % CODE_MODULUS
                counts["code_gap"] += 1
                continue
            if value - value != 0.0:  # NaN or infinite (a float32 never overflows this)
                counts["non_finite"] += 1
                continue
            if value < low or value > high:
                counts["out_of_range"] += 1
                continue
            accepted += 1
            key = service if group.key_is_service else code
            stamps = group.stamps
            generation = group.generation
            if key != group.key or stamps[position] == generation:
                generation = group.generation = generation + 1
                group.key = key
                group.count = 0
            stamps[position] = generation
            group.values[position] = value * to_si
            count = group.count = group.count + 1
            if count == group.size:
                self._complete(group, key, t)
                group.generation += 1
                group.key = -1
        self._accepted += accepted
        return accepted

    def drain(self, bus: can.BusABC, clock: Callable[[], float] = time.monotonic) -> int:
        """Feed every frame waiting on ``bus`` without blocking; returns how many were read."""
        count = 0
        while (message := bus.recv(0.0)) is not None:
            self.feed_batch((message,), clock())
            count += 1
        return count

    def _complete(self, group: _Group, key: int, t: float) -> None:
        values = [group.values[i] for i in group.field_positions]
        value: object
        if group.name == "ahrs":
            p, q, r, ax, ay, az, phi, theta, psi, beta = values
            value = AhrsSample(
                lane=self.lane,
                seq=group.unwrap(key, allow_same=False),
                t_s=t,
                p=p,
                q=q,
                r=r,
                ax=ax,
                ay=ay,
                az=az,
                phi=phi,
                theta=theta,
                psi=psi,
                beta=beta,
                quaternion=quaternion_from_euler(phi, theta, psi) if self._quaternions else None,
            )
        elif group.name == "surface_commands":
            value = SurfaceCommand(
                lane=self.lane,
                source_seq=group.unwrap(key, allow_same=True),
                t_s=t,
                surfaces=Surfaces(*values),
            )
            if self._latency is not None:
                self._latency.note_command_received(self.lane, key, t)
        elif group.name == "surface_positions":
            value = Surfaces(*values)
        else:
            value = PilotControls(*values)
        group.latest = value
        group.latest_t = t
        group.stale_counted = False

    def _latest(self, name: str, now: float) -> object | None:
        group = self._groups.get(name)
        if group is None:
            raise LinkConfigurationError(f"lane {self.lane} has no {name} signals in its ID map")
        if group.latest is None:
            return None
        if now - group.latest_t > group.stale_after_s:
            if not group.stale_counted:
                self._counts["stale"] += 1
                group.stale_counted = True
            return None
        return group.latest

    def latest_ahrs(self, now: float) -> AhrsSample | None:
        """The newest complete, valid, not stale AHRS sample of this lane (``t_s`` = receive)."""
        value = self._latest("ahrs", now)
        assert value is None or isinstance(value, AhrsSample)
        return value

    def latest_command(self, now: float) -> SurfaceCommand | None:
        """The newest complete, valid, not stale surface command of this lane."""
        value = self._latest("surface_commands", now)
        assert value is None or isinstance(value, SurfaceCommand)
        return value

    def latest_surface_positions(self, now: float) -> Surfaces | None:
        """The newest complete, valid, not stale surface positions on this lane's bus."""
        value = self._latest("surface_positions", now)
        assert value is None or isinstance(value, Surfaces)
        return value

    def latest_pilot_controls(self, now: float) -> PilotControls | None:
        """The newest complete, valid, not stale pilot controls on this lane's bus."""
        value = self._latest("pilot_controls", now)
        assert value is None or isinstance(value, PilotControls)
        return value
