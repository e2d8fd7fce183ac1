"""CANaerospace frame codec: SI values in, 8-byte FLOAT frames out (and the byte layout back).

Frame layout (11-bit ID, DLC 8): byte 0 node-ID, byte 1 data type (``FLOAT`` = 2), byte 2
service code, byte 3 message code, bytes 4-7 the value as a big-endian IEEE float32 in the
wire unit of the ID map. SI <-> wire conversion (g, deg/s, deg) happens here and nowhere else.

Codes, chosen so that latency can be traced without synchronised clocks:

* AHRS frames: message code = ``seq % 256`` of the sample. Every sample sends every AHRS ID
  once, so this is also the per-ID rolling counter CANaerospace asks for (255 wraps to 0).
  Service code 0.
* Surface-command frames: message code = the ID's own rolling counter (starting at 0),
  service code = ``source_seq % 256``, i.e. the message code of the AHRS sample the command was
  computed from. The bench looks that code up in its own send time stamps
  (``links.can.latency.LatencyTracker``).
* Surface positions and pilot controls: message code = the ID's own rolling counter, service 0.

The quaternion of ``AhrsSample`` is not sent: receivers rebuild it from roll, pitch and heading
(``plant.kinematics.quaternion_from_euler``).
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from copy import deepcopy
from operator import attrgetter
from typing import Any, Final

import can

from links.can.idmap import IdMap, SignalSpec
from links.can.pilot_controls import PilotControls
from links.errors import FrameError, LinkConfigurationError
from links.messages import SurfaceCommand
from plant.state import AhrsSample, Surfaces

DATA_TYPE_FLOAT: Final = 2
FRAME_DLC: Final = 8
CODE_MODULUS: Final = 256
FRAME: Final = struct.Struct(">BBBBf")
"""node-ID, data type, service code, message code, float32 value (big-endian)."""


class CanFrame(can.Message):
    """A ``can.Message`` whose deep copy is a plain field-by-field copy.

    python-can's ``virtual`` bus deep-copies every frame once per receiving bus; the generic
    ``Message.__deepcopy__`` copies the data ``bytearray`` through ``copy``'s reduce protocol
    and builds the copy through ``Message.__init__``, which checks again what was checked when
    this frame was built. The copy is an ordinary, independent ``can.Message`` with equal
    fields.
    """

    __slots__ = ()

    def __deepcopy__(self, memo: dict[int, Any] | None) -> can.Message:
        channel = self.channel
        if not (channel is None or isinstance(channel, str | int)):
            channel = deepcopy(channel, memo)
        copy = can.Message.__new__(can.Message)
        copy.timestamp = self.timestamp
        copy.arbitration_id = self.arbitration_id
        copy.is_extended_id = self.is_extended_id
        copy.is_remote_frame = self.is_remote_frame
        copy.is_error_frame = self.is_error_frame
        copy.channel = channel
        copy.dlc = self.dlc
        copy.data = bytearray(self.data)
        copy.is_fd = self.is_fd
        copy.is_rx = self.is_rx
        copy.bitrate_switch = self.bitrate_switch
        copy.error_state_indicator = self.error_state_indicator
        return copy

    @classmethod
    def data_frame(cls, timestamp: float, arbitration_id: int, payload: bytes) -> CanFrame:
        """A classic 11-bit data frame of 8 bytes, its fields set directly.

        ``Message.__init__`` takes a dozen keyword arguments and normalises each: for the
        frames the codec builds (valid by construction) that is most of an encode's cost
        (1.8 us against 0.7 us here). The result equals the frame ``__init__`` would build
        (a test compares every field).
        """
        frame = _new_message(cls)
        frame.timestamp = timestamp
        frame.arbitration_id = arbitration_id
        frame.is_extended_id = False
        frame.is_remote_frame = False
        frame.is_error_frame = False
        frame.channel = None
        frame.dlc = FRAME_DLC
        frame.data = bytearray(payload)
        frame.is_fd = False
        frame.is_rx = True
        frame.bitrate_switch = False
        frame.error_state_indicator = False
        return frame


_new_message: Final = can.Message.__new__


class _GroupEncoder:
    """Precomputed IDs, factors, wraps and field getter of one group on one lane."""

    __slots__ = ("counters", "fields", "node_id", "single", "specs")

    def __init__(self, signals: Sequence[SignalSpec], node_id: int) -> None:
        self.specs = tuple((s.can_id, s.si_to_wire, s.wrap) for s in signals)
        self.fields = attrgetter(*(s.field for s in signals))
        self.single = len(signals) == 1
        self.node_id = node_id
        self.counters = [0] * len(signals)

    def encode(
        self, source: object, code: int | None, service: int, timestamp: float
    ) -> list[can.Message]:
        values = self.fields(source)
        if self.single:
            values = (values,)
        frames: list[can.Message] = []
        append, pack, build = frames.append, FRAME.pack, CanFrame.data_frame
        counters, node_id = self.counters, self.node_id
        for index, (can_id, factor, wrap) in enumerate(self.specs):
            wire = values[index] * factor
            if wrap is not None:
                wire %= wrap
            if code is None:
                message_code = counters[index]
                counters[index] = (message_code + 1) % CODE_MODULUS
            else:
                message_code = code
            try:
                payload = pack(node_id, DATA_TYPE_FLOAT, service, message_code, wire)
            except OverflowError as error:
                raise FrameError(
                    "out_of_range", f"ID {can_id}: {wire!r} overflows float32"
                ) from error
            append(build(timestamp, can_id, payload))
        return frames


class LaneEncoder:
    """Turns one lane's shared messages into CANaerospace frames for that lane's bus.

    Holds the per-ID rolling counters, so use one encoder per sender and lane. Frames carry
    ``timestamp`` (give the monotonic send time, it ends up in the logs).
    """

    def __init__(self, id_map: IdMap, lane: str) -> None:
        spec = id_map.lane(lane)
        self.lane = lane
        self._groups: dict[str, _GroupEncoder] = {}
        for group, group_spec in id_map.groups.items():
            signals = id_map.group_signals(lane, group)
            if signals:
                self._groups[group] = _GroupEncoder(signals, spec.node_id(group_spec.sender))
        self._source = id_map.source

    def _group(self, group: str, lane: str) -> _GroupEncoder:
        if lane != self.lane:
            raise LinkConfigurationError(f"lane {lane} data given to lane {self.lane}'s encoder")
        try:
            return self._groups[group]
        except KeyError:
            raise LinkConfigurationError(
                f"{self._source}: signals: lane {self.lane} has no {group} signals"
            ) from None

    def encode_ahrs(self, sample: AhrsSample, timestamp: float = 0.0) -> list[can.Message]:
        """One frame per AHRS ID, message code ``sample.seq % 256``."""
        encoder = self._group("ahrs", sample.lane)
        return encoder.encode(sample, sample.seq % CODE_MODULUS, 0, timestamp)

    def encode_command(self, command: SurfaceCommand, timestamp: float = 0.0) -> list[can.Message]:
        """One frame per command ID; service code ``command.source_seq % 256``."""
        encoder = self._group("surface_commands", command.lane)
        service = command.source_seq % CODE_MODULUS
        return encoder.encode(command.surfaces, None, service, timestamp)

    def encode_surface_positions(
        self, surfaces: Surfaces, timestamp: float = 0.0
    ) -> list[can.Message]:
        """One frame per surface-position ID (306-310 by default)."""
        return self._group("surface_positions", self.lane).encode(surfaces, None, 0, timestamp)

    def encode_pilot_controls(
        self, controls: PilotControls, timestamp: float = 0.0
    ) -> list[can.Message]:
        """One frame per pilot-control ID (400-403 by default)."""
        return self._group("pilot_controls", self.lane).encode(controls, None, 0, timestamp)
