"""Arming the autopilot over its MAVLink API link, the way MAVSDK and pymavlink scripts do.

PX4 takes no command on the simulator link: ``SimulatorMavlink::handle_message`` handles
HIL_SENSOR, HIL_GPS, HIL_STATE_QUATERNION, RC_CHANNELS and a few sensor messages, and nothing
else (no COMMAND_LONG). Commands go to one of its ``mavlink`` instances; SITL's
``px4-rc.mavlink`` starts the API/offboard link on UDP local port ``14580 + instance``
sending to remote port ``14540 + instance``. So the bench listens where that link sends
(default ``udpin:127.0.0.1:14540``), learns the autopilot's address from its HEARTBEAT, and
sends COMMAND_LONG ``MAV_CMD_COMPONENT_ARM_DISARM`` (param1 = 1) back to it; the COMMAND_ACK
and any STATUSTEXT (PX4 says there why it refuses) are kept for the error message.
"""

from __future__ import annotations

import msgspec

from links.mavlink.dialect import MavMessage, mavlink2
from links.mavlink.link import LinkIdentity, MavlinkLink
from links.mavlink.transport import MavutilTransport

DEFAULT_COMMAND_URL = "udpin:127.0.0.1:14540"
ARM_DISARM = mavlink2.MAV_CMD_COMPONENT_ARM_DISARM
BENCH_IDENTITY = LinkIdentity(system_id=255, component_id=mavlink2.MAV_COMP_ID_MISSIONPLANNER)
"""What the bench sends as on the API link: a ground station's ids."""


class ArmingState(msgspec.Struct):
    """What the API link told so far."""

    heartbeats: int = 0
    requests: int = 0
    last_ack: str | None = None
    last_text: str | None = None


class ArmingLink:
    """The bench's end of the autopilot's API link: arm requests out, acks and texts in."""

    def __init__(self, url: str = DEFAULT_COMMAND_URL, target_system: int = 1) -> None:
        self.url = url
        self.target_system = target_system
        self.state = ArmingState()
        self.link = MavlinkLink(MavutilTransport(url), BENCH_IDENTITY)

    def poll(self) -> None:
        """Take in what arrived: heartbeats, the arm command's ack, status texts."""
        for message in self.link.receive():
            self._note(message)

    def _note(self, message: MavMessage) -> None:
        kind = message.get_type()
        if kind == "HEARTBEAT" and message.get_srcSystem() == self.target_system:
            self.state.heartbeats += 1
        elif kind == "COMMAND_ACK" and message.command == ARM_DISARM:
            result = mavlink2.enums["MAV_RESULT"].get(message.result)
            self.state.last_ack = f"result {message.result}" if result is None else result.name
        elif kind == "STATUSTEXT":
            self.state.last_text = str(message.text).rstrip("\x00")

    def request_arm(self) -> bool:
        """Send the arm command, once the autopilot's heartbeat told where; whether it went."""
        if not self.state.heartbeats:
            return False
        self.link.send(
            mavlink2.MAVLink_command_long_message(
                self.target_system,
                mavlink2.MAV_COMP_ID_AUTOPILOT1,
                ARM_DISARM,
                0,
                1,
                0,
                0,
                0,
                0,
                0,
                0,
            )
        )
        self.state.requests += 1
        return True

    def describe(self) -> str:
        """What the link heard, for an error message."""
        state = self.state
        if not state.heartbeats:
            return f"no HEARTBEAT from system {self.target_system} on {self.url}"
        said = f"{state.requests} arm request(s) on {self.url}, last COMMAND_ACK {state.last_ack}"
        return said + (f", last STATUSTEXT {state.last_text!r}" if state.last_text else "")

    def close(self) -> None:
        """Close the socket; twice is harmless."""
        self.link.close()
