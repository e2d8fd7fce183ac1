"""PX4 simulator-interface messages the bench sends: HIL_SENSOR, HIL_GPS, HIL_STATE_QUATERNION.

HIL_SENSOR carries one AHRS lane each, with a fixed ``id`` per lane (lane A 0, B 1, C 2):
PX4's ``SimulatorMavlink`` keeps an accelerometer and gyro per id below 3 and a magnetometer
and barometer per id below 2, and drops the whole message when an id is out of range for a
sensor it carries. ``fields_updated`` holds exactly PX4's ``SensorSource`` bits of what the
message carries (:data:`ACCEL`, :data:`GYRO`, :data:`MAG`, :data:`BARO`, :data:`DIFF_PRESS`):
accelerometer and gyro from the lane's sample (m/s^2, rad/s, FRD body axes), magnetometer
(gauss, body axes) and barometer (absolute pressure hPa, pressure altitude m, temperature degC)
on ids 0 and 1, differential pressure (hPa) on id 0 only (PX4 publishes one airspeed sensor).
"""

from __future__ import annotations

import math

import msgspec

from links.mavlink.dialect import MavMessage, mavlink2
from links.mavlink.hil_environment import Position, field_in_body_axes, isa
from plant.kinematics import quaternion_from_euler
from plant.state import GRAVITY_M_S2, AhrsSample, AircraftState

ACCEL = 0b111
GYRO = 0b111000
MAG = 0b111000000
BARO = 0b1101000000000
DIFF_PRESS = 0b10000000000
"""PX4's ``SensorSource`` bits (``SimulatorMavlink.hpp``); BARO: pressure, altitude, temperature."""
IMU_IDS = 3
"""PX4's ``ACCEL_COUNT_MAX`` and ``GYRO_COUNT_MAX``."""
MAG_BARO_IDS = 2
"""PX4's ``MAG_COUNT_MAX`` and ``BARO_COUNT_MAX``."""
KELVIN_OFFSET = 273.15


class HilSensors(msgspec.Struct, frozen=True):
    """Which of PX4's sensors beyond accelerometer and gyro the bench simulates."""

    mag: bool = True
    baro: bool = True
    airspeed: bool = True


class AirData(msgspec.Struct, frozen=True):
    """One step's truth for the magnetometer, barometer and airspeed sensor."""

    mag_body_gauss: tuple[float, float, float]
    pressure_hpa: float
    pressure_altitude_m: float
    temperature_c: float
    diff_pressure_hpa: float


def air_data(
    state: AircraftState,
    position: Position,
    true_airspeed_m_s: float,
    field_ned_gauss: tuple[float, float, float],
) -> AirData:
    """The magnetometer's field at the truth attitude, the standard atmosphere at the truth
    altitude, and the dynamic pressure of the true airspeed there."""
    atmosphere = isa(position.alt_m)
    dynamic_pa = 0.5 * atmosphere.density_kg_m3 * true_airspeed_m_s**2
    return AirData(
        mag_body_gauss=field_in_body_axes(field_ned_gauss, state.phi, state.theta, state.psi),
        pressure_hpa=atmosphere.pressure_pa / 100.0,
        pressure_altitude_m=position.alt_m,
        temperature_c=atmosphere.temperature_k - KELVIN_OFFSET,
        diff_pressure_hpa=dynamic_pa / 100.0,
    )


def sensor_fields(sensor_id: int, sensors: HilSensors) -> int:
    """``fields_updated`` of a lane's HIL_SENSOR on ``sensor_id`` (see the module docstring)."""
    fields = ACCEL | GYRO if sensor_id < IMU_IDS else 0
    if sensor_id < MAG_BARO_IDS:
        fields |= (MAG if sensors.mag else 0) | (BARO if sensors.baro else 0)
    if sensor_id == 0 and sensors.airspeed:
        fields |= DIFF_PRESS
    return fields


def hil_sensor(
    sensor_id: int, time_usec: int, sample: AhrsSample | None, air: AirData, fields: int
) -> MavMessage:
    """HIL_SENSOR of one lane; ``sample`` None (a silent lane) sends nothing but the time
    (``fields`` must then be 0: id 0 still steps PX4's clock)."""
    accel_gyro = (
        (0.0,) * 6
        if sample is None
        else (sample.ax, sample.ay, sample.az, sample.p, sample.q, sample.r)
    )
    mag = air.mag_body_gauss if fields & MAG else (0.0, 0.0, 0.0)
    baro = fields & BARO == BARO
    return mavlink2.MAVLink_hil_sensor_message(
        time_usec,
        *accel_gyro,
        *mag,
        air.pressure_hpa if baro else 0.0,
        air.diff_pressure_hpa if fields & DIFF_PRESS else 0.0,
        air.pressure_altitude_m if baro else 0.0,
        air.temperature_c if baro else 0.0,
        fields,
        sensor_id,
    )


def _clamp(value: float, low: int, high: int) -> int:
    return max(low, min(high, round(value))) if math.isfinite(value) else 0


def hil_state_quaternion(
    state: AircraftState,
    time_usec: int,
    position: Position,
    velocity_ned: tuple[float, float, float],
    true_airspeed_m_s: float,
) -> MavMessage:
    """HIL_STATE_QUATERNION: truth attitude, rates, position, NED velocity (cm/s), accel (mG)."""
    vn, ve, vd = velocity_ned
    mg = 1000.0 / GRAVITY_M_S2
    return mavlink2.MAVLink_hil_state_quaternion_message(
        time_usec,
        list(quaternion_from_euler(state.phi, state.theta, state.psi)),
        state.p,
        state.q,
        state.r,
        round(position.lat_deg * 1e7),
        round(position.lon_deg * 1e7),
        round(position.alt_m * 1000),
        _clamp(vn * 100, -32768, 32767),
        _clamp(ve * 100, -32768, 32767),
        _clamp(vd * 100, -32768, 32767),
        _clamp(true_airspeed_m_s * 100, 0, 65535),
        _clamp(true_airspeed_m_s * 100, 0, 65535),
        _clamp(state.ax * mg, -32768, 32767),
        _clamp(state.ay * mg, -32768, 32767),
        _clamp(state.az * mg, -32768, 32767),
    )


def hil_gps(
    time_utc_usec: int, position: Position, velocity_ned: tuple[float, float, float]
) -> MavMessage:
    """HIL_GPS: a 3D fix at the integrated position with the NED velocity.

    ``time_usec`` is UTC (microseconds since the Unix epoch): PX4 copies it into
    ``sensor_gps.time_utc_usec`` (``handle_message_hil_gps``), and Gazebo Classic's GPS
    plugin sends its start's wall-clock time plus the simulated time there.
    """
    vn, ve, vd = velocity_ned
    ground_speed = math.hypot(vn, ve)
    cog = math.degrees(math.atan2(ve, vn)) % 360.0
    return mavlink2.MAVLink_hil_gps_message(
        time_utc_usec,
        3,
        round(position.lat_deg * 1e7),
        round(position.lon_deg * 1e7),
        round(position.alt_m * 1000),
        100,
        100,
        _clamp(ground_speed * 100, 0, 65534),
        _clamp(vn * 100, -32768, 32767),
        _clamp(ve * 100, -32768, 32767),
        _clamp(vd * 100, -32768, 32767),
        _clamp(cog * 100, 0, 35999),
        10,
        0,
        0,
    )
