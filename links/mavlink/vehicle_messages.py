"""Encoders from a :class:`VehicleSnapshot` to the vehicle telemetry messages.

Conventions: HEARTBEAT says fixed wing, generic autopilot, custom mode bit 0 = SAS engaged
(``MAV_MODE_FLAG_STABILIZE_ENABLED`` set too), and ``system_status`` STANDBY (SAS off, all
lanes healthy), ACTIVE (SAS on, all lanes healthy), CRITICAL (some lane failed) or EMERGENCY
(no healthy lane). SYS_STATUS marks gyro, accelerometer and AHRS present and enabled, healthy
only while every lane is healthy; angular-rate control is present, enabled while the SAS is
engaged, healthy while at least one lane is; ``errors_count1`` is the number of failed lanes.
SERVO_OUTPUT_RAW maps surfaces to PWM: 1500 µs centre, ±500 µs at the full-scale deflection.
"""

from __future__ import annotations

import math

import msgspec

from links.errors import LinkConfigurationError
from links.mavlink.commands import SAS_CUSTOM_MODE
from links.mavlink.dialect import MavMessage, mavlink2
from links.mavlink.snapshot import VehicleSnapshot
from plant.kinematics import quaternion_from_euler
from plant.state import AhrsSample, Surfaces

_IMU_FIELDS = 0x3F  # x/y/z acc and x/y/z gyro updated (HIGHRES_IMU_UPDATED_FLAGS)
_SENSORS = (
    mavlink2.MAV_SYS_STATUS_SENSOR_3D_GYRO
    | mavlink2.MAV_SYS_STATUS_SENSOR_3D_ACCEL
    | mavlink2.MAV_SYS_STATUS_AHRS
)
_RATE_CONTROL = mavlink2.MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL


class ServoChannel(msgspec.Struct, frozen=True):
    """Which SERVO_OUTPUT_RAW servo (1..8) shows a surface, and the deflection at 2000 µs."""

    servo: int
    full_scale_rad: float

    def __post_init__(self) -> None:
        if not 1 <= self.servo <= 8 or not self.full_scale_rad > 0:
            raise LinkConfigurationError(f"servo channel {self}: servo 1..8, full scale > 0")


class ServoOutputMap(msgspec.Struct, frozen=True):
    """Surface-to-servo map; the default follows the fixed-wing habit 1 aileron, 2 elevator,
    4 rudder. ``collective`` (a helicopter's, on the throttle's servo 3 by habit) is shown
    only when given."""

    xi: ServoChannel = ServoChannel(1, math.radians(20.0))
    eta: ServoChannel = ServoChannel(2, math.radians(20.0))
    zeta: ServoChannel = ServoChannel(4, math.radians(30.0))
    collective: ServoChannel | None = None

    def pwm(self, surfaces: Surfaces) -> list[int]:
        """Eight servo values in µs (0 for unused servos)."""
        out = [0] * 8
        shown = [
            (self.xi, surfaces.xi_rad),
            (self.eta, surfaces.eta_rad),
            (self.zeta, surfaces.zeta_rad),
        ]
        if self.collective is not None:
            shown.append((self.collective, surfaces.collective_rad))
        for channel, value in shown:
            ratio = value / channel.full_scale_rad if math.isfinite(value) else 0.0
            out[channel.servo - 1] = round(1500 + 500 * max(-1.0, min(1.0, ratio)))
        return out


def _time_boot_ms(t_s: float) -> int:
    return int(max(t_s, 0.0) * 1000) & 0xFFFFFFFF


def _time_usec(t_s: float) -> int:
    return int(max(t_s, 0.0) * 1e6)


def heartbeat(snapshot: VehicleSnapshot) -> MavMessage:
    """HEARTBEAT with mode and state from SAS and lanes."""
    base = mavlink2.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    custom = 0
    if snapshot.sas_engaged:
        base |= mavlink2.MAV_MODE_FLAG_STABILIZE_ENABLED
        custom |= SAS_CUSTOM_MODE
    healthy = snapshot.healthy_lanes
    if healthy == 0:
        state = mavlink2.MAV_STATE_EMERGENCY
    elif healthy < len(snapshot.lanes):
        state = mavlink2.MAV_STATE_CRITICAL
    elif snapshot.sas_engaged:
        state = mavlink2.MAV_STATE_ACTIVE
    else:
        state = mavlink2.MAV_STATE_STANDBY
    return mavlink2.MAVLink_heartbeat_message(
        mavlink2.MAV_TYPE_FIXED_WING, mavlink2.MAV_AUTOPILOT_GENERIC, base, custom, state, 3
    )


def sys_status(snapshot: VehicleSnapshot) -> MavMessage:
    """SYS_STATUS with sensor bits driven by lane health."""
    healthy = snapshot.healthy_lanes
    failed = len(snapshot.lanes) - healthy
    present = _SENSORS | _RATE_CONTROL
    enabled = _SENSORS | (_RATE_CONTROL if snapshot.sas_engaged else 0)
    health = (_SENSORS if failed == 0 else 0) | (_RATE_CONTROL if healthy > 0 else 0)
    return mavlink2.MAVLink_sys_status_message(
        present, enabled, health, 0, 0xFFFF, -1, -1, 0, 0, failed, 0, 0, 0
    )


def _quaternion(snapshot: VehicleSnapshot) -> tuple[float, float, float, float]:
    a = snapshot.attitude
    if isinstance(a, AhrsSample) and a.quaternion is not None:
        return a.quaternion
    return quaternion_from_euler(a.phi, a.theta, a.psi)


def attitude(snapshot: VehicleSnapshot) -> MavMessage:
    """ATTITUDE (rad, rad/s)."""
    a = snapshot.attitude
    return mavlink2.MAVLink_attitude_message(
        _time_boot_ms(snapshot.t_s), a.phi, a.theta, a.psi, a.p, a.q, a.r
    )


def attitude_quaternion(snapshot: VehicleSnapshot) -> MavMessage:
    """ATTITUDE_QUATERNION (w, x, y, z; rad/s)."""
    a = snapshot.attitude
    w, x, y, z = _quaternion(snapshot)
    return mavlink2.MAVLink_attitude_quaternion_message(
        _time_boot_ms(snapshot.t_s), w, x, y, z, a.p, a.q, a.r, [0.0, 0.0, 0.0, 0.0]
    )


def highres_imu(snapshot: VehicleSnapshot) -> MavMessage:
    """HIGHRES_IMU: specific force (m/s^2) and rates (rad/s), FRD body axes."""
    a = snapshot.attitude
    return mavlink2.MAVLink_highres_imu_message(
        _time_usec(snapshot.t_s),
        a.ax,
        a.ay,
        a.az,
        a.p,
        a.q,
        a.r,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        _IMU_FIELDS,
        0,
    )


def vfr_hud(snapshot: VehicleSnapshot) -> MavMessage:
    """VFR_HUD: airspeed, heading in whole degrees 0..359, altitude and climb."""
    heading = round(math.degrees(snapshot.attitude.psi)) % 360
    return mavlink2.MAVLink_vfr_hud_message(
        snapshot.airspeed_m_s,
        snapshot.airspeed_m_s,
        heading,
        0,
        snapshot.altitude_m,
        snapshot.climb_rate_m_s,
    )


def servo_output_raw(snapshot: VehicleSnapshot, servo_map: ServoOutputMap) -> MavMessage:
    """SERVO_OUTPUT_RAW: surface positions as PWM µs."""
    pwm = servo_map.pwm(snapshot.surfaces)
    return mavlink2.MAVLink_servo_output_raw_message(_time_usec(snapshot.t_s) & 0xFFFFFFFF, 0, *pwm)


def encode(name: str, snapshot: VehicleSnapshot, servo_map: ServoOutputMap) -> MavMessage:
    """The telemetry message ``name`` for ``snapshot``."""
    if name == "SERVO_OUTPUT_RAW":
        return servo_output_raw(snapshot, servo_map)
    encoders = {
        "HEARTBEAT": heartbeat,
        "SYS_STATUS": sys_status,
        "ATTITUDE": attitude,
        "ATTITUDE_QUATERNION": attitude_quaternion,
        "HIGHRES_IMU": highres_imu,
        "VFR_HUD": vfr_hud,
    }
    return encoders[name](snapshot)
