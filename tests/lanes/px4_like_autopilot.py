"""An autopilot that behaves on the HIL link the way PX4's source says PX4 does: pymavlink only,
no project imports, run as its own process.

What it follows, and where PX4 does it:

* TCP client of the simulator port, retrying until the simulator listens
  (``SimulatorMavlink::run``); on connecting it sends a HEARTBEAT and a COMMAND_LONG
  SET_MESSAGE_INTERVAL for HIL_STATE_QUATERNION, as PX4 does there;
* its clock is the ``time_usec`` of the last HIL_SENSOR with ``id`` 0, the only id that steps
  it (``handle_message_hil_sensor``); other ids never step it;
* a HIL_SENSOR whose ``fields_updated`` carries accelerometer or gyro data on id 3 or more,
  or magnetometer or barometer data on id 2 or more, is dropped whole (``update_sensors``
  returns on the first out-of-range sensor);
* arming (COMMAND_LONG MAV_CMD_COMPONENT_ARM_DISARM on its API link, a UDP socket that sends
  HEARTBEATs to the API port, as ``px4-rc.mavlink``'s onboard link does to 14540) is refused
  without magnetometer and barometer data (``SYS_HAS_MAG``, ``SYS_HAS_BARO`` default 1):
  COMMAND_ACK TEMPORARILY_REJECTED and a STATUSTEXT in the spirit of PX4's health checks;
* its control chain starts ``REPLY_AFTER`` clock steps after its first sensor data; until then
  it answers nothing (PX4 sends HIL_ACTUATOR_CONTROLS only once ``actuator_outputs`` exist);
* HIL_ACTUATOR_CONTROLS carry its clock as ``time_usec``, ``mode`` 1 (custom) plus 128 when
  armed, ``flags`` 1 (lockstep), and all-zero controls while disarmed
  (``actuator_controls_from_outputs``);
* controls are per output channel in the stock SITL plane's layout (airframe
  ``1030_gazebo-classic_plane``: controls[2] rudder, [4] motor, [5] left aileron, [6] right
  aileron, [7] elevator), each servo -1..1 with positive meaning positive body torque (the left
  aileron's torque is negative, so it moves opposite to the right one for a roll).

Its law: elevator ``eta = BIAS - GAIN * q`` (deg, q in deg/s from the step's first gyro, id 0
unless that lane is silent), limited to ``AUTHORITY`` deg; a steady ``ROLL`` deg of aileron
(left -ROLL, right +ROLL); full scale 20 deg. ``--disarm-after K`` disarms K clock steps after
arming (as a PX4 failsafe would). HEARTBEATs go out every 0.2 s, not PX4's 1 s, to keep the
tests short.

Prints one JSON line at the end: steps, answers, dropped messages, arm requests, whether it
armed, its first reply's time, and every HIL_SENSOR's ``[time_usec, id, fields_updated]``.
"""

import argparse
import contextlib
import json
import math
import select
import signal
import socket
import time
from typing import Any

from pymavlink.dialects.v20 import common as mavlink2

ACCEL = 0b111
GYRO = 0b111000
MAG = 0b111000000
BARO = 0b1101000000000
ARMED = 128
CUSTOM = 1
LOCKSTEP = 1
FULL_SCALE_DEG = 20.0
HEARTBEAT_S = 0.2
ELEVATOR, LEFT_AILERON, RIGHT_AILERON, RUDDER, MOTOR = 7, 5, 6, 2, 4


def connect(port: int, within_s: float) -> socket.socket:
    """Connect to the simulator, retrying like PX4 until it listens."""
    deadline = time.monotonic() + within_s
    while True:
        try:
            sock = socket.create_connection(("127.0.0.1", port), timeout=1.0)
        except OSError:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.05)
            continue
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        sock.setblocking(False)
        return sock


class Px4Like:
    """The autopilot's state: clock, sensors seen, arming, the control chain."""

    def __init__(self, args: argparse.Namespace) -> None:
        self.args = args
        self.mav = mavlink2.MAVLink(None, srcSystem=1, srcComponent=1)
        self.clock_usec = 0
        self.steps = 0
        self.first_data_step: int | None = None
        self.answered_step = -1
        self.answers = 0
        self.first_reply_usec: int | None = None
        self.dropped = 0
        self.mag = False
        self.baro = False
        self.armed = False
        self.armed_step: int | None = None
        self.ever_armed = False
        self.arm_requests = 0
        self.sensors: list[list[int]] = []
        self.sim = connect(args.hil_port, 30.0)
        self.api = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.api.bind(("127.0.0.1", 0))
        self.api.setblocking(False)
        self.send_sim(mavlink2.MAVLink_heartbeat_message(1, 12, 0, 0, 0, 3))
        interval = mavlink2.MAVLink_command_long_message(
            0, 0, 511, 0, mavlink2.MAVLINK_MSG_ID_HIL_STATE_QUATERNION, 5000, 0, 0, 0, 0, 0
        )
        self.send_sim(interval)

    def send_sim(self, message: Any) -> None:
        data = message.pack(self.mav)
        self.sim.setblocking(True)
        self.sim.sendall(data)
        self.sim.setblocking(False)

    def send_api(self, message: Any, address: tuple[str, int]) -> None:
        self.api.sendto(message.pack(self.mav), address)

    def heartbeat(self) -> None:
        base_mode = CUSTOM | (ARMED if self.armed else 0)
        beat = mavlink2.MAVLink_heartbeat_message(1, 12, base_mode, 0, 4, 3)
        self.send_api(beat, ("127.0.0.1", self.args.api_port))

    def on_sensor(self, m: Any) -> None:
        sensor_id, fields, t_usec = m.id, m.fields_updated, m.time_usec
        self.sensors.append([t_usec, sensor_id, fields])
        if sensor_id == 0:
            self.clock_usec = t_usec
            self.steps += 1
            after = self.args.disarm_after
            if self.armed_step is not None and after is not None:
                self.armed = self.armed and self.steps - self.armed_step < after
        for bits, limit in ((ACCEL, 3), (GYRO, 3), (MAG, 2), (BARO, 2)):
            if fields & bits == bits and sensor_id >= limit:
                self.dropped += 1
                return
        if fields & (ACCEL | GYRO) and self.first_data_step is None:
            self.first_data_step = self.steps
        self.mag = self.mag or fields & MAG == MAG
        self.baro = self.baro or fields & BARO == BARO
        if fields & GYRO == GYRO and self.answered_step != self.steps:
            self.answered_step = self.steps
            self.control(math.degrees(m.ygyro))

    def control(self, q_dps: float) -> None:
        """The step's control output, once the chain runs (see the module docstring)."""
        if (
            self.first_data_step is None
            or self.steps - self.first_data_step < self.args.reply_after
        ):
            return
        controls = [0.0] * 16
        if self.armed:
            eta = self.args.bias_deg - self.args.gain * q_dps
            eta = max(-self.args.authority_deg, min(self.args.authority_deg, eta))
            controls[ELEVATOR] = eta / FULL_SCALE_DEG
            controls[LEFT_AILERON] = -self.args.roll_deg / FULL_SCALE_DEG
            controls[RIGHT_AILERON] = self.args.roll_deg / FULL_SCALE_DEG
            controls[MOTOR] = 0.5
        mode = CUSTOM | (ARMED if self.armed else 0)
        self.send_sim(
            mavlink2.MAVLink_hil_actuator_controls_message(
                self.clock_usec, controls, mode, LOCKSTEP
            )
        )
        self.answers += 1
        if self.first_reply_usec is None:
            self.first_reply_usec = self.clock_usec

    def on_command(self, m: Any, address: tuple[str, int]) -> None:
        if m.command != mavlink2.MAV_CMD_COMPONENT_ARM_DISARM or m.target_system not in (0, 1):
            return
        self.arm_requests += 1
        missing = [
            name for name, seen in (("Compass", self.mag), ("Barometer", self.baro)) if not seen
        ]
        if m.param1 == 1 and not missing:
            self.armed = self.ever_armed = True
            self.armed_step = self.steps
            result = mavlink2.MAV_RESULT_ACCEPTED
        else:
            result = mavlink2.MAV_RESULT_TEMPORARILY_REJECTED
            text = f"Preflight Fail: {missing[0]} Sensor 0 missing".encode()
            self.send_api(mavlink2.MAVLink_statustext_message(2, text), address)
        self.send_api(mavlink2.MAVLink_command_ack_message(m.command, result), address)

    def run(self, seconds: float, stopped: list[int]) -> None:
        end = time.monotonic() + seconds
        next_beat = 0.0
        while time.monotonic() < end and not stopped:
            if time.monotonic() >= next_beat:
                self.heartbeat()
                next_beat = time.monotonic() + HEARTBEAT_S
            readable, _, _ = select.select([self.sim, self.api], [], [], 0.05)
            if self.api in readable:
                data, address = self.api.recvfrom(65536)
                for m in self.mav.parse_buffer(data) or []:
                    if m.get_type() == "COMMAND_LONG":
                        self.on_command(m, address)
            if self.sim in readable:
                try:
                    data = self.sim.recv(65536)
                except (BlockingIOError, InterruptedError):
                    continue
                if not data:
                    return  # the bench closed the simulator link: the run is over
                for m in self.mav.parse_buffer(data) or []:
                    if m.get_type() == "HIL_SENSOR":
                        self.on_sensor(m)

    def report(self) -> dict[str, object]:
        return {
            "steps": self.steps,
            "answers": self.answers,
            "first_reply_usec": self.first_reply_usec,
            "dropped": self.dropped,
            "arm_requests": self.arm_requests,
            "armed": self.ever_armed,
            "sensors": self.sensors,
        }


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--hil-port", type=int, required=True)
    parser.add_argument("--api-port", type=int, required=True)
    parser.add_argument("--reply-after", type=int, default=40)
    parser.add_argument("--gain", type=float, default=0.12)
    parser.add_argument("--bias-deg", type=float, default=0.0)
    parser.add_argument("--authority-deg", type=float, default=2.0)
    parser.add_argument("--roll-deg", type=float, default=0.0)
    parser.add_argument("--disarm-after", type=int, default=None)
    parser.add_argument("--seconds", type=float, default=60.0)
    args = parser.parse_args()
    stopped: list[int] = []
    signal.signal(signal.SIGTERM, lambda signum, _frame: stopped.append(signum))
    autopilot = Px4Like(args)
    with contextlib.suppress(ConnectionError, OSError):  # the bench went away mid-send
        autopilot.run(args.seconds, stopped)
    print(json.dumps(autopilot.report()), flush=True)


if __name__ == "__main__":
    main()
