"""PX4-compatible HIL endpoint: the bench plays the simulator, an autopilot plays the FCC.

Like PX4's simulator interface, the bench listens on TCP (default 127.0.0.1:4560) and the
autopilot connects (PX4's ``px4-rc.simulator``: ``simulator_mavlink start -c 4560``). Each
step sends one HIL_SENSOR per AHRS lane on the lane's fixed ``id`` (the lane's place in
``HilConfig.lanes``: A 0, B 1, C 2), and an id-0 HIL_SENSOR with ``fields_updated`` 0 when
lane A has no sample (PX4 sets its clock from id 0 only, ``handle_message_hil_sensor``), then
at ``gps_rate_hz`` a HIL_GPS and last HIL_STATE_QUATERNION, all stamped with the step's
``time_usec`` (HIL_GPS with UTC, see :func:`~links.mavlink.hil_messages.hil_gps`). The
position integrates the velocity from the origin. The autopilot answers with
HIL_ACTUATOR_CONTROLS stamped with its own clock, i.e. the last id-0 time it received;
replies with a non-finite or out-of-range mapped control are rejected and counted, and once
the autopilot has answered armed (``mode`` with ``MAV_MODE_FLAG_SAFETY_ARMED``) a reply
without that bit is rejected and counted too (``disarmed_replies``): PX4 sends zeros then.

``time_offset_usec`` shifts the bench's time on the wire: the start-up
(:mod:`links.mavlink.hil_startup`) runs PX4's clock before the scenario's time 0, which then
continues it.

* Lockstep (:meth:`HilEndpoint.step_lockstep`): waits for the reply to this step — the first
  valid HIL_ACTUATOR_CONTROLS with ``time_usec`` at or after the step's — and returns it, or a
  :class:`LockstepTimeout` after ``lockstep_timeout_s`` (counted). Replies older than the step
  (e.g. a late answer to a step that timed out) are discarded and counted as stale.
* Real time (:meth:`HilEndpoint.step_realtime`): sends without waiting and returns the latest
  valid reply received so far.
"""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Sequence
from pathlib import Path

import msgspec

from links.errors import LinkConfigurationError
from links.mavlink.dialect import MavMessage, mavlink2
from links.mavlink.hil_environment import FlightPath, GeoOrigin, ned_velocity
from links.mavlink.hil_messages import (
    IMU_IDS,
    HilSensors,
    air_data,
    hil_gps,
    hil_sensor,
    hil_state_quaternion,
    sensor_fields,
)
from links.mavlink.hil_outputs import ActuatorChannelMap
from links.mavlink.link import LinkIdentity, MavlinkLink
from links.mavlink.signing import SigningConfig
from links.mavlink.tlog import TlogWriter
from links.mavlink.transport import TcpListenerTransport
from plant.state import AhrsSample, AircraftState, Surfaces

DEFAULT_HIL_PORT = 4560
ARMED = mavlink2.MAV_MODE_FLAG_SAFETY_ARMED
"""The armed bit (128) of HIL_ACTUATOR_CONTROLS ``mode`` (PX4: ``mode_flag_armed``)."""


class HilConfig(msgspec.Struct, frozen=True):
    """HIL endpoint settings; ``utc_start_usec`` None takes the wall clock at the start."""

    host: str = "127.0.0.1"
    port: int = DEFAULT_HIL_PORT
    identity: LinkIdentity = msgspec.field(default_factory=LinkIdentity)
    channel_map: ActuatorChannelMap = msgspec.field(default_factory=ActuatorChannelMap)
    lockstep_timeout_s: float = 1.0
    trim_airspeed_m_s: float = 0.0
    origin: GeoOrigin = msgspec.field(default_factory=GeoOrigin)
    gps_rate_hz: float = 0.0
    sensors: HilSensors = msgspec.field(default_factory=HilSensors)
    lanes: tuple[str, ...] = ("A", "B", "C")
    utc_start_usec: int | None = None
    signing: SigningConfig | None = None
    tlog_path: Path | None = None

    def __post_init__(self) -> None:
        if not self.lockstep_timeout_s > 0:
            raise LinkConfigurationError(f"HIL lockstep_timeout_s {self.lockstep_timeout_s} <= 0")
        if not 0 <= self.port <= 65535:
            raise LinkConfigurationError(f"HIL port {self.port} not in 0..65535")
        if not (math.isfinite(self.gps_rate_hz) and self.gps_rate_hz >= 0):
            raise LinkConfigurationError(f"HIL gps_rate_hz {self.gps_rate_hz} < 0")
        if not 1 <= len(self.lanes) <= IMU_IDS:
            raise LinkConfigurationError(
                f"HIL lanes {list(self.lanes)}: PX4 takes 1 to {IMU_IDS} sensor ids"
            )


class ActuatorReply(msgspec.Struct, frozen=True):
    """A valid HIL_ACTUATOR_CONTROLS: its time stamp, the mapped surfaces and the raw controls."""

    time_usec: int
    surfaces: Surfaces
    controls: tuple[float, ...]
    mode: int
    flags: int

    @property
    def armed(self) -> bool:
        """Whether the autopilot says it is armed (``mode`` has the armed bit)."""
        return bool(self.mode & ARMED)


class LockstepTimeout(msgspec.Struct, frozen=True):
    """No reply to the step stamped ``time_usec`` within ``waited_s``."""

    time_usec: int
    waited_s: float


class HilCounters(msgspec.Struct):
    """HIL exchange statistics."""

    sensor_steps: int = 0
    replies: int = 0
    stale_replies: int = 0
    rejected_non_finite: int = 0
    rejected_out_of_range: int = 0
    disarmed_replies: int = 0
    lockstep_timeouts: int = 0
    ignored: int = 0


class HilEndpoint:
    """The simulator side of PX4's HIL interface, for one autopilot at a time."""

    def __init__(self, config: HilConfig, tlog: TlogWriter | None = None) -> None:
        self.config = config
        self.counters = HilCounters()
        self.transport = TcpListenerTransport(config.host, config.port)
        self._owned_tlog = TlogWriter(config.tlog_path) if config.tlog_path else None
        self._tlog = tlog if tlog is not None else self._owned_tlog
        self.link = MavlinkLink(self.transport, config.identity, config.signing, self._tlog)
        self._pending: deque[MavMessage] = deque()
        self._next_gps_usec: int | None = None
        self._path = FlightPath(config.origin)
        self._utc_start_usec = (
            config.utc_start_usec if config.utc_start_usec is not None else time.time_ns() // 1000
        )
        self.time_offset_usec = 0
        self.armed = False
        """True once the autopilot has answered armed; its disarmed replies are refused since."""
        self.latest: ActuatorReply | None = None
        self.first: ActuatorReply | None = None
        """The first valid reply (the start-up reports it: several may arrive between polls)."""

    @property
    def address(self) -> tuple[str, int]:
        """Bound (host, port)."""
        return self.transport.address

    @property
    def connected(self) -> bool:
        """True while an autopilot is connected."""
        return self.transport.connected

    def wait_for_autopilot(self, timeout_s: float) -> bool:
        """Block (set-up only) until an autopilot connects or ``timeout_s`` passes."""
        deadline = time.monotonic() + timeout_s
        while not self.connected:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                return False
            self.transport.wait_readable(min(remaining, 0.05))
            self._pending.extend(self.link.receive())
        return True

    def wire_time_usec(self, t_s: float) -> int:
        """The ``time_usec`` the autopilot sees for bench time ``t_s``."""
        return self.time_offset_usec + round(t_s * 1e6)

    def send_sensors(self, samples: Sequence[AhrsSample], state: AircraftState, t_s: float) -> int:
        """Send one step's HIL messages without waiting; returns the step's ``time_usec``."""
        cfg = self.config
        time_usec = self.wire_time_usec(t_s)
        wire_s = time_usec / 1e6
        body = (cfg.trim_airspeed_m_s + state.u, state.v, state.w)
        velocity = ned_velocity(state.phi, state.theta, state.psi, body)
        airspeed = math.sqrt(sum(c * c for c in body))
        position = self._path.advance(wire_s, velocity)
        air = air_data(state, position, airspeed, cfg.origin.field_ned_gauss)
        by_lane = {sample.lane: sample for sample in samples}
        for sensor_id, lane in enumerate(cfg.lanes):
            sample = by_lane.get(lane)
            if sample is None and sensor_id != 0:
                continue
            fields = 0 if sample is None else sensor_fields(sensor_id, cfg.sensors)
            self.link.send(hil_sensor(sensor_id, time_usec, sample, air, fields))
        if cfg.gps_rate_hz > 0 and (
            self._next_gps_usec is None or time_usec >= self._next_gps_usec
        ):
            self._next_gps_usec = time_usec + round(1e6 / cfg.gps_rate_hz)
            self.link.send(hil_gps(self._utc_start_usec + time_usec, position, velocity))
        self.link.send(hil_state_quaternion(state, time_usec, position, velocity, airspeed))
        self.counters.sensor_steps += 1
        return time_usec

    def _accept(self, message: MavMessage, min_time_usec: int) -> ActuatorReply | None:
        """A valid reply from ``message`` at or after ``min_time_usec``, else None (counted)."""
        if message.get_type() != "HIL_ACTUATOR_CONTROLS":
            self.counters.ignored += 1  # PX4's HEARTBEAT and SET_MESSAGE_INTERVAL, say
            return None
        controls = [float(c) for c in message.controls]
        reason = self.config.channel_map.check(controls)
        if reason == "non_finite":
            self.counters.rejected_non_finite += 1
            return None
        if reason == "out_of_range":
            self.counters.rejected_out_of_range += 1
            return None
        if message.time_usec < min_time_usec:
            self.counters.stale_replies += 1
            return None
        reply = ActuatorReply(
            time_usec=int(message.time_usec),
            surfaces=self.config.channel_map.surfaces(controls),
            controls=tuple(controls),
            mode=int(message.mode),
            flags=int(message.flags),
        )
        if self.armed and not reply.armed:
            self.counters.disarmed_replies += 1
            return None
        self.armed = self.armed or reply.armed
        self.counters.replies += 1
        self.latest = reply
        if self.first is None:
            self.first = reply
        return reply

    def step_lockstep(
        self, samples: Sequence[AhrsSample], state: AircraftState, t_s: float
    ) -> ActuatorReply | LockstepTimeout:
        """Send a step and wait for its reply (or time out, counted)."""
        time_usec = self.send_sensors(samples, state, t_s)
        start = time.monotonic()
        deadline = start + self.config.lockstep_timeout_s
        while True:
            while self._pending:
                reply = self._accept(self._pending.popleft(), time_usec)
                if reply is not None:
                    return reply
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                self.counters.lockstep_timeouts += 1
                return LockstepTimeout(time_usec, time.monotonic() - start)
            self.transport.wait_readable(remaining)
            self._pending.extend(self.link.receive())

    def step_realtime(
        self, samples: Sequence[AhrsSample], state: AircraftState, t_s: float
    ) -> ActuatorReply | None:
        """Send a step without waiting; the latest valid reply so far (None before the first)."""
        self.send_sensors(samples, state, t_s)
        return self.poll()

    def poll(self) -> ActuatorReply | None:
        """Take in whatever has arrived without sending; the latest valid reply so far."""
        self._pending.extend(self.link.receive())
        while self._pending:
            self._accept(self._pending.popleft(), 0)
        return self.latest

    def close(self) -> None:
        """Close the socket and the tlog this endpoint opened; closing twice is harmless."""
        self.link.close()
        if self._owned_tlog is not None:
            self._owned_tlog.close()
