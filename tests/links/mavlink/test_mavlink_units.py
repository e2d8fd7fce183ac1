"""Fast checks of the pieces: schedule, lane-health bits, parameter refusals, endpoint strings."""

from __future__ import annotations

import math

import pytest
from mavlink_support import snapshot
from msgspec.structs import replace
from pymavlink.dialects.v20 import common as mavlink2

from links.errors import LinkConfigurationError
from links.mavlink import FailureType, FailureUnit, ParameterSpec, ParameterTable
from links.mavlink.scheduler import MessageScheduler
from links.mavlink.transport import MavutilTransport
from links.mavlink.vehicle_messages import (
    ServoOutputMap,
    attitude_quaternion,
    heartbeat,
    servo_output_raw,
    sys_status,
)
from plant.kinematics import quaternion_from_euler


def test_schedule_keeps_absolute_deadlines() -> None:
    scheduler = MessageScheduler({"ATTITUDE": 10.0, "HEARTBEAT": 0.0})
    sent = [t / 1000 for t in range(0, 2000, 7) if "ATTITUDE" in scheduler.due(t / 1000)]
    assert len(sent) == 20  # 2 s at 10 Hz, loop period 7 ms does not bend the rate
    assert scheduler.interval_s("HEARTBEAT") is None
    assert not scheduler.set_interval_us("ATTITUDE", 10.0)  # faster than 1 kHz refused
    with pytest.raises(LinkConfigurationError, match="BOGUS"):
        MessageScheduler({"BOGUS": 1.0})


def test_lane_health_drives_status_bits() -> None:
    ahrs = mavlink2.MAV_SYS_STATUS_AHRS
    rate = mavlink2.MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL
    healthy = sys_status(snapshot(0.0, sas=True))
    degraded = sys_status(snapshot(0.0, sas=True, healthy=(True, False, True)))
    dead = sys_status(snapshot(0.0, sas=True, healthy=(False, False, False)))
    assert healthy.onboard_control_sensors_health & ahrs and degraded.errors_count1 == 1
    assert not degraded.onboard_control_sensors_health & ahrs
    assert degraded.onboard_control_sensors_health & rate
    assert not dead.onboard_control_sensors_health & rate
    assert heartbeat(snapshot(0.0, healthy=(True, False, True))).system_status == (
        mavlink2.MAV_STATE_CRITICAL
    )
    assert heartbeat(snapshot(0.0, healthy=(False,) * 3)).system_status == (
        mavlink2.MAV_STATE_EMERGENCY
    )
    servo = servo_output_raw(snapshot(0.0), ServoOutputMap())
    assert servo.servo2_raw == round(1500 + 500 * 0.1 / math.radians(20.0))  # eta 0.1 rad


def test_parameter_table_refuses_bad_values() -> None:
    table = ParameterTable([ParameterSpec("SAS_GQ", 0.5, 0.0, 2.0, validator=lambda v: v != 1.0)])
    assert not table.set("SAS_GQ", math.nan)
    assert not table.set("SAS_GQ", 2.5)
    assert not table.set("SAS_GQ", 1.0)
    assert not table.set("NOPE", 1.0)
    assert table.value("SAS_GQ") == 0.5 and table.take_changes() == []
    with pytest.raises(LinkConfigurationError):
        table.register(ParameterSpec("A_NAME_LONGER_THAN_16", 0.0))
    with pytest.raises(LinkConfigurationError):
        table.register(ParameterSpec("SAS_GQ", 0.5))
    with pytest.raises(LinkConfigurationError):
        table.register(ParameterSpec("SAS_X", 3.0, 0.0, 2.0))


def test_enums_match_the_dialect() -> None:
    for unit in FailureUnit:
        assert getattr(mavlink2, f"FAILURE_UNIT_{unit.name}") == unit.value
    for kind in FailureType:
        assert getattr(mavlink2, f"FAILURE_TYPE_{kind.name}") == kind.value


@pytest.mark.parametrize("url", ["", "udp:127.0.0.1", "udpout:127.0.0.1", "tcp:host:99999", "x"])
def test_bad_connection_strings_are_config_errors(url: str) -> None:
    with pytest.raises(LinkConfigurationError, match="MAVLink endpoint"):
        MavutilTransport(url)


def test_attitude_quaternion_is_the_samples_own_or_rebuilt_from_its_angles() -> None:
    sent = snapshot(1.0)
    sample = sent.attitude
    own = attitude_quaternion(sent)
    assert [own.q1, own.q2, own.q3, own.q4] == pytest.approx(sample.quaternion, abs=1e-7)
    without = replace(sent, attitude=replace(sample, quaternion=None))
    rebuilt = attitude_quaternion(without)
    expected = quaternion_from_euler(sample.phi, sample.theta, sample.psi)
    assert [rebuilt.q1, rebuilt.q2, rebuilt.q3, rebuilt.q4] == pytest.approx(expected, abs=1e-7)
