"""Vehicle telemetry: the bench as a MAVLink vehicle for ground stations.

The bench drives it from its own synchronous loop with two non-blocking calls: ``poll(now_s)``
answers everything that arrived (parameters, commands, TIMESYNC) and ``publish(snapshot,
now_s)`` sends whatever the schedule says is due. Events go out at once via ``statustext``.
Requests from the ground station reach the bench through the ``handler`` callback, which
decides (its answer becomes the COMMAND_ACK); parameter changes are read back from the
``ParameterTable``.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import msgspec

from links.errors import LinkConfigurationError
from links.mavlink.commands import (
    AHRS_FAILURE_UNITS,
    CommandService,
    FailureUnit,
    RequestHandler,
)
from links.mavlink.dialect import MavMessage, mavlink2
from links.mavlink.link import LinkIdentity, MavlinkLink
from links.mavlink.parameters import ParameterService, ParameterTable
from links.mavlink.scheduler import DEFAULT_RATES_HZ, MessageScheduler
from links.mavlink.signing import SigningConfig
from links.mavlink.snapshot import VehicleSnapshot
from links.mavlink.tlog import TlogWriter
from links.mavlink.transport import MavutilTransport
from links.mavlink.vehicle_messages import ServoOutputMap, encode

DEFAULT_TELEMETRY_URL = "udpout:127.0.0.1:14550"
_STATUSTEXT_CHUNK = 50


class TelemetryConfig(msgspec.Struct, frozen=True):
    """Where and how the vehicle telemetry talks. ``url`` is any pymavlink connection string."""

    url: str = DEFAULT_TELEMETRY_URL
    identity: LinkIdentity = msgspec.field(default_factory=LinkIdentity)
    rates_hz: Mapping[str, float] = msgspec.field(default_factory=lambda: dict(DEFAULT_RATES_HZ))
    lane_names: tuple[str, ...] = ("A", "B", "C")
    servo_map: ServoOutputMap = msgspec.field(default_factory=ServoOutputMap)
    failure_units: frozenset[FailureUnit] = AHRS_FAILURE_UNITS
    signing: SigningConfig | None = None
    tlog_path: Path | None = None


class TelemetryCounters(msgspec.Struct):
    """Inbound traffic the telemetry did not act on."""

    not_for_us: int = 0
    ignored: int = 0
    timesync_answered: int = 0


class VehicleTelemetry:
    """Publishes vehicle telemetry and serves parameters and commands on one MAVLink link."""

    def __init__(
        self,
        config: TelemetryConfig,
        parameters: ParameterTable,
        handler: RequestHandler,
        tlog: TlogWriter | None = None,
    ) -> None:
        if not config.lane_names:
            raise LinkConfigurationError("telemetry needs at least one lane name")
        self.config = config
        self.scheduler = MessageScheduler(config.rates_hz)
        self.parameters = ParameterService(parameters)
        self.commands = CommandService(
            handler, self.scheduler, len(config.lane_names), config.failure_units
        )
        self.counters = TelemetryCounters()
        self._owned_tlog = TlogWriter(config.tlog_path) if config.tlog_path else None
        self._tlog = tlog if tlog is not None else self._owned_tlog
        self.transport = MavutilTransport(config.url)
        self.link = MavlinkLink(self.transport, config.identity, config.signing, self._tlog)
        self._now_s = 0.0
        self._statustext_id = 0

    def _for_us(self, message: MavMessage) -> bool:
        target_system = getattr(message, "target_system", 0)
        target_component = getattr(message, "target_component", 0)
        identity = self.config.identity
        return target_system in (0, identity.system_id) and target_component in (
            0,
            identity.component_id,
        )

    def poll(self, now_s: float) -> int:
        """Handle every message that has arrived; returns how many were received."""
        self._now_s = now_s
        messages = self.link.receive()
        for message in messages:
            for reply in self._replies(message):
                self.link.send(reply)
        return len(messages)

    def _replies(self, message: MavMessage) -> list[MavMessage]:
        kind = message.get_type()
        if kind in ("PARAM_REQUEST_LIST", "PARAM_REQUEST_READ", "PARAM_SET", "COMMAND_LONG"):
            if not self._for_us(message):
                self.counters.not_for_us += 1
                return []
            if kind == "COMMAND_LONG":
                return self.commands.handle(message)
            return self.parameters.handle(message)
        if kind == "TIMESYNC" and message.tc1 == 0:
            self.counters.timesync_answered += 1
            return [mavlink2.MAVLink_timesync_message(int(self._now_s * 1e9), message.ts1)]
        self.counters.ignored += 1
        return []

    def publish(self, snapshot: VehicleSnapshot, now_s: float) -> int:
        """Send the messages due at ``now_s``; returns how many were sent."""
        due = self.due(now_s)
        for name in due:
            self.send_named(name, snapshot)
        return len(due)

    def due(self, now_s: float) -> list[str]:
        """Names of the messages the schedule has due at ``now_s`` (each is due again one of
        its periods later): send each with :meth:`send_named`, now or a little later."""
        self._now_s = now_s
        return self.scheduler.due(now_s)

    def send_named(self, name: str, snapshot: VehicleSnapshot) -> None:
        """Encode telemetry message ``name`` (as :meth:`due` gives it) from ``snapshot`` and
        send it."""
        self.link.send(encode(name, snapshot, self.config.servo_map))

    def send_parameter(self, name: str) -> None:
        """Send the PARAM_VALUE of ``name`` now (a value taken back after it was echoed)."""
        self.link.send(self.parameters.value_message(name))

    def statustext(self, severity: int, text: str) -> None:
        """Send an event now as STATUSTEXT (chunked beyond 50 characters).

        ``severity`` is a ``MAV_SEVERITY`` (0 emergency .. 7 debug).
        """
        if not 0 <= severity <= 7:
            raise LinkConfigurationError(f"STATUSTEXT severity {severity} not in 0..7")
        data = text.encode("utf-8", errors="replace")
        if len(data) <= _STATUSTEXT_CHUNK:
            self.link.send(mavlink2.MAVLink_statustext_message(severity, data, 0, 0))
            return
        self._statustext_id = self._statustext_id % 0xFFFF + 1
        chunks = [data[i : i + _STATUSTEXT_CHUNK] for i in range(0, len(data), _STATUSTEXT_CHUNK)]
        if len(chunks[-1]) == _STATUSTEXT_CHUNK:
            chunks.append(b"")
        for seq, chunk in enumerate(chunks):
            message = mavlink2.MAVLink_statustext_message(severity, chunk, self._statustext_id, seq)
            self.link.send(message)

    def close(self) -> None:
        """Close the link and the tlog this object opened; closing twice is harmless."""
        self.link.close()
        if self._owned_tlog is not None:
            self._owned_tlog.close()
