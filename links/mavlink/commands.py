"""COMMAND_LONG handling: SAS engage/disengage, failure injection, message intervals.

Command choices (documented for ground-station users):

* **SAS engage/disengage**: ``MAV_CMD_DO_SET_MODE`` (176) with param1 = base mode including
  ``MAV_MODE_FLAG_CUSTOM_MODE_ENABLED`` (1) and param2 = custom mode, where bit 0
  (:data:`SAS_CUSTOM_MODE`) engages the SAS and 0 disengages it. HEARTBEAT reports the same
  custom mode, so a ground station's mode display matches. Other custom modes are denied.
* **Failure injection**: ``MAV_CMD_INJECT_FAILURE`` (420): param1 = ``FAILURE_UNIT``,
  param2 = ``FAILURE_TYPE``, param3 = instance; as the MAVLink spec says, 0 means all
  instances, otherwise instance ``n`` is AHRS lane index ``n - 1``.
* ``MAV_CMD_SET_MESSAGE_INTERVAL`` (511), ``MAV_CMD_GET_MESSAGE_INTERVAL`` (510) and
  ``MAV_CMD_REQUEST_MESSAGE`` (512) act on the telemetry schedule.

Unknown commands get ``MAV_RESULT_UNSUPPORTED``; malformed parameters, and requests the bench
refuses, get ``MAV_RESULT_DENIED``; accepted ones ``MAV_RESULT_ACCEPTED``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Collection
from enum import IntEnum

import msgspec

from links.mavlink.dialect import MavMessage, mavlink2
from links.mavlink.scheduler import MessageScheduler

SAS_CUSTOM_MODE = 1
"""Custom-mode bit that means "SAS engaged" in DO_SET_MODE and HEARTBEAT."""


class MavResult(IntEnum):
    """The ``MAV_RESULT`` values this vehicle answers with."""

    ACCEPTED = 0
    DENIED = 2
    UNSUPPORTED = 3


class FailureUnit(IntEnum):
    """MAVLink ``FAILURE_UNIT`` values (same numbers as the MAVLink common dialect)."""

    SENSOR_GYRO = 0
    SENSOR_ACCEL = 1
    SENSOR_MAG = 2
    SENSOR_BARO = 3
    SENSOR_GPS = 4
    SENSOR_OPTICAL_FLOW = 5
    SENSOR_VIO = 6
    SENSOR_DISTANCE_SENSOR = 7
    SENSOR_AIRSPEED = 8
    SYSTEM_BATTERY = 100
    SYSTEM_MOTOR = 101
    SYSTEM_SERVO = 102
    SYSTEM_AVOIDANCE = 103
    SYSTEM_RC_SIGNAL = 104
    SYSTEM_MAVLINK_SIGNAL = 105


class FailureType(IntEnum):
    """MAVLink ``FAILURE_TYPE`` values (same numbers as the MAVLink common dialect)."""

    OK = 0
    OFF = 1
    STUCK = 2
    GARBAGE = 3
    WRONG = 4
    SLOW = 5
    DELAYED = 6
    INTERMITTENT = 7


AHRS_FAILURE_UNITS = frozenset({FailureUnit.SENSOR_GYRO, FailureUnit.SENSOR_ACCEL})
"""Units an AHRS lane has fault hooks for; others are denied unless configured."""


class SasEngageRequest(msgspec.Struct, frozen=True):
    """A ground station asks to engage (True) or disengage (False) the SAS."""

    engage: bool


class FailureInjectionRequest(msgspec.Struct, frozen=True):
    """Inject ``failure_type`` into ``unit`` of lane ``lane_index`` (None = every lane)."""

    unit: FailureUnit
    failure_type: FailureType
    lane_index: int | None


VehicleRequest = SasEngageRequest | FailureInjectionRequest
RequestHandler = Callable[[VehicleRequest], bool]
"""The bench's decision on a request: True accepts (ACCEPTED), False refuses (DENIED)."""


class CommandCounters(msgspec.Struct):
    """COMMAND_LONG outcomes by MAV_RESULT."""

    accepted: int = 0
    denied: int = 0
    unsupported: int = 0


def _as_int(value: float, low: int, high: int) -> int | None:
    """``value`` as an integer in ``[low, high]``, or None if it is not one."""
    if not math.isfinite(value) or value != int(value) or not low <= value <= high:
        return None
    return int(value)


class CommandService:
    """Turns COMMAND_LONG messages into requests for the bench or schedule changes, and ACKs."""

    def __init__(
        self,
        handler: RequestHandler,
        scheduler: MessageScheduler,
        lane_count: int,
        failure_units: Collection[FailureUnit] = AHRS_FAILURE_UNITS,
    ) -> None:
        self._handler = handler
        self._scheduler = scheduler
        self._lane_count = lane_count
        self._failure_units = frozenset(failure_units)
        self.counters = CommandCounters()

    def handle(self, message: MavMessage) -> list[MavMessage]:
        """COMMAND_ACK (preceded by MESSAGE_INTERVAL for GET_MESSAGE_INTERVAL)."""
        replies: list[MavMessage] = []
        result = self._execute(message, replies)
        if result == MavResult.ACCEPTED:
            self.counters.accepted += 1
        elif result == MavResult.DENIED:
            self.counters.denied += 1
        else:
            self.counters.unsupported += 1
        header = message.get_header()
        replies.append(
            mavlink2.MAVLink_command_ack_message(
                message.command, int(result), 0, 0, header.srcSystem, header.srcComponent
            )
        )
        return replies

    def _execute(self, message: MavMessage, replies: list[MavMessage]) -> MavResult:
        command = message.command
        p = (message.param1, message.param2, message.param3)
        if command == mavlink2.MAV_CMD_DO_SET_MODE:
            return self._set_mode(p[0], p[1])
        if command == mavlink2.MAV_CMD_INJECT_FAILURE:
            return self._inject(p[0], p[1], p[2])
        if command == mavlink2.MAV_CMD_SET_MESSAGE_INTERVAL:
            name = self._message_name(p[0])
            ok = name is not None and self._scheduler.set_interval_us(name, p[1])
            return MavResult.ACCEPTED if ok else MavResult.DENIED
        if command == mavlink2.MAV_CMD_GET_MESSAGE_INTERVAL:
            name = self._message_name(p[0])
            if name is None:
                return MavResult.DENIED
            interval = self._scheduler.interval_s(name)
            interval_us = -1 if interval is None else round(interval * 1e6)
            replies.append(mavlink2.MAVLink_message_interval_message(int(p[0]), interval_us))
            return MavResult.ACCEPTED
        if command == mavlink2.MAV_CMD_REQUEST_MESSAGE:
            name = self._message_name(p[0])
            ok = name is not None and self._scheduler.request_once(name)
            return MavResult.ACCEPTED if ok else MavResult.DENIED
        return MavResult.UNSUPPORTED

    @staticmethod
    def _message_name(msg_id: float) -> str | None:
        number = _as_int(msg_id, 0, 0xFFFFFF)
        msgtype = None if number is None else mavlink2.mavlink_map.get(number)
        return None if msgtype is None else str(msgtype.msgname)

    def _decide(self, request: VehicleRequest) -> MavResult:
        accepted = self._handler(request)
        return MavResult.ACCEPTED if accepted else MavResult.DENIED

    def _set_mode(self, base_mode: float, custom_mode: float) -> MavResult:
        base = _as_int(base_mode, 0, 255)
        custom = _as_int(custom_mode, 0, SAS_CUSTOM_MODE)
        if base is None or custom is None or not base & mavlink2.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
            return MavResult.DENIED
        return self._decide(SasEngageRequest(engage=bool(custom & SAS_CUSTOM_MODE)))

    def _inject(self, unit_value: float, type_value: float, instance_value: float) -> MavResult:
        unit = _as_int(unit_value, 0, 255)
        kind = _as_int(type_value, 0, max(FailureType))
        instance = _as_int(instance_value, 0, self._lane_count)
        if unit is None or kind is None or instance is None:
            return MavResult.DENIED
        if unit not in {u.value for u in self._failure_units}:
            return MavResult.DENIED
        lane = None if instance == 0 else instance - 1
        request = FailureInjectionRequest(FailureUnit(unit), FailureType(kind), lane)
        return self._decide(request)
