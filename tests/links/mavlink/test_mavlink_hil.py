"""The HIL endpoint's exchange with an autopilot process: three-lane HIL_SENSOR, lockstep
replies, rejections, timeouts, the position and air data it sends.

The autopilot script here stands in for the reply side of the exchange only: it answers each
step from the first one, stamped with the step's time, never armed (``mode`` 0), on test
channels, so that the endpoint's matching and rejection rules can be exercised step by step.
How a PX4 starts up, arms and lays out its outputs is the PX4-like peer's part
(``tests/lanes/px4_like_autopilot.py``, ``tests/lanes/test_px4_hil.py``)."""

from __future__ import annotations

import json
import math
import socket
import time
from collections.abc import Callable
from typing import Any

import pytest
from mavlink_support import ClientProcess, aircraft_state, lane_sample
from msgspec.structs import replace

from links.errors import LinkConfigurationError
from links.mavlink import (
    ActuatorChannel,
    ActuatorChannelMap,
    ActuatorReply,
    GeoOrigin,
    HilConfig,
    HilEndpoint,
    LockstepTimeout,
)
from links.mavlink.dialect import mavlink2
from links.mavlink.hil_environment import EARTH_RADIUS_M
from links.mavlink.hil_startup import StartUpError, StartUpTimeouts, start_up

LOCKSTEP_STEPS = 10
REALTIME_STEPS = 5
LATE_STEP = 4
BAD_STEP = 6
DT_S = 0.004
LOCKSTEP_TIMEOUT_S = 2.0
"""The endpoint's wait for each lockstep reply: long enough for a busy host's autopilot process
to answer every step but the one it holds back (which costs this long)."""
WAIT_S = 30.0
"""Upper bound of the test's waits on the autopilot process (reached only on failure)."""

AUTOPILOT_SCRIPT = """
port, steps, late_step, bad_step = map(int, sys.argv[1:5])
conn = mavutil.mavlink_connection(
    "tcp:127.0.0.1:%d" % port, source_system=1, source_component=1, retries=0
)

def controls(step):
    return [0.1 * (step % 5 - 2), -0.05 * step / 10, 0.5 if step % 2 else -0.5] + [0.0] * 13

record = {"sensors": [], "gps": 0, "states": []}
late = None
for step in range(steps):
    sensors = []
    while True:
        m = conn.recv_match(
            type=["HIL_SENSOR", "HIL_STATE_QUATERNION", "HIL_GPS"], blocking=True, timeout=30
        )
        if m is None:
            sys.exit("no HIL message within 30 s at step %d" % step)
        if m.get_type() == "HIL_SENSOR":
            sensors.append([m.time_usec, m.id, m.fields_updated, m.xgyro, m.ygyro, m.zgyro,
                            m.xacc, m.yacc, m.zacc])
        elif m.get_type() == "HIL_GPS":
            record["gps"] += 1
        else:
            record["states"].append([m.time_usec, list(m.attitude_quaternion), m.true_airspeed])
            break
    record["sensors"].append(sensors)
    t = sensors[0][0]
    if late is not None:
        conn.mav.hil_actuator_controls_send(late[0], controls(late[1]), 0, 1)
        late = None
    if step == late_step:
        late = (t, step)
        continue
    if step == bad_step:
        nan = controls(step)
        nan[0] = float("nan")
        conn.mav.hil_actuator_controls_send(t, nan, 0, 1)
        wild = controls(step)
        wild[1] = 1.5
        conn.mav.hil_actuator_controls_send(t, wild, 0, 1)
    conn.mav.hil_actuator_controls_send(t, controls(step), 0, 1)
print(json.dumps(record), flush=True)
"""


def expected_controls(step: int) -> list[float]:
    return [0.1 * (step % 5 - 2), -0.05 * step / 10, 0.5 if step % 2 else -0.5]


def test_autopilot_process_lockstep_and_realtime(client: Callable[..., ClientProcess]) -> None:
    channel_map = ActuatorChannelMap(
        xi=(ActuatorChannel(0, 0.3),),
        eta=(ActuatorChannel(1, 0.4, sign=-1.0),),
        zeta=(ActuatorChannel(2, 0.5),),
    )
    config = HilConfig(
        port=0,
        channel_map=channel_map,
        lockstep_timeout_s=LOCKSTEP_TIMEOUT_S,
        trim_airspeed_m_s=60.0,
        gps_rate_hz=50.0,
    )
    endpoint = HilEndpoint(config)
    total = LOCKSTEP_STEPS + REALTIME_STEPS
    autopilot = client(
        AUTOPILOT_SCRIPT, str(endpoint.address[1]), str(total), str(LATE_STEP), str(BAD_STEP)
    )
    try:
        assert endpoint.wait_for_autopilot(WAIT_S)
        results: list[ActuatorReply | LockstepTimeout] = []
        for step in range(LOCKSTEP_STEPS):
            t = step * DT_S
            samples = [lane_sample(i, t, step) for i in range(3)]
            results.append(endpoint.step_lockstep(samples, aircraft_state(t), t))
        for step in range(LOCKSTEP_STEPS, total):
            t = step * DT_S
            endpoint.step_realtime(
                [lane_sample(i, t, step) for i in range(3)], aircraft_state(t), t
            )
            time.sleep(0.02)
        last_usec = round((total - 1) * DT_S * 1e6)
        deadline = time.monotonic() + WAIT_S
        while time.monotonic() < deadline:
            latest = endpoint.poll()
            if latest is not None and latest.time_usec == last_usec:
                break
            time.sleep(0.01)
        record = json.loads(autopilot.finish(WAIT_S))
    finally:
        endpoint.close()

    # Lockstep is exact: every step but the late one got its own reply, stamped with its time.
    for step, result in enumerate(results):
        step_usec = round(step * DT_S * 1e6)
        if step == LATE_STEP:
            assert isinstance(result, LockstepTimeout)
            assert result.time_usec == step_usec and result.waited_s >= LOCKSTEP_TIMEOUT_S
            continue
        assert isinstance(result, ActuatorReply), step
        assert result.time_usec == step_usec
        u = expected_controls(step)
        assert result.surfaces.xi_rad == pytest.approx(0.3 * u[0], abs=1e-6)
        assert result.surfaces.eta_rad == pytest.approx(-0.4 * u[1], abs=1e-6)
        assert result.surfaces.zeta_rad == pytest.approx(0.5 * u[2], abs=1e-6)
    counters = endpoint.counters
    assert counters.sensor_steps == total
    assert counters.lockstep_timeouts == 1
    assert counters.stale_replies == 1  # the late answer to the timed-out step
    assert counters.rejected_non_finite == 1
    assert counters.rejected_out_of_range == 1
    assert counters.replies == total - 1
    assert endpoint.latest is not None and endpoint.latest.time_usec == last_usec

    # HIL_SENSOR: one per lane, ids 0..2, PX4's SensorSource bits (mag and baro on ids 0 and
    # 1, differential pressure on id 0), SI units as sent.
    assert len(record["sensors"]) == total
    for step, sensors in enumerate(record["sensors"]):
        assert [s[1] for s in sensors] == [0, 1, 2]
        for lane, (t_usec, _, fields, gx, gy, gz, ax, ay, az) in enumerate(sensors):
            sample = lane_sample(lane)
            assert t_usec == round(step * DT_S * 1e6)
            assert fields == (0x1FFF, 0x1BFF, 0x3F)[lane]
            got = [gx, gy, gz, ax, ay, az]
            want = [sample.p, sample.q, sample.r, sample.ax, sample.ay, sample.az]
            assert got == pytest.approx(want, rel=1e-6)
    q_time, quaternion, true_airspeed_cm_s = record["states"][0]
    assert q_time == 0
    assert math.sqrt(sum(c * c for c in quaternion)) == pytest.approx(1.0, abs=1e-6)
    assert true_airspeed_cm_s == round(math.sqrt(61.0**2 + 0.5**2) * 100)
    assert record["gps"] >= total * DT_S * 50.0 * 0.5


def test_lockstep_timeout_without_autopilot_is_reported() -> None:
    endpoint = HilEndpoint(HilConfig(port=0, lockstep_timeout_s=0.05))
    try:
        result = endpoint.step_lockstep([lane_sample(0)], aircraft_state(), 1.0)
        assert isinstance(result, LockstepTimeout)
        assert result.time_usec == 1_000_000
        assert endpoint.counters.lockstep_timeouts == 1
        assert endpoint.step_realtime([lane_sample(0)], aircraft_state(), 1.01) is None
    finally:
        endpoint.close()
        endpoint.close()


def test_channel_map_rejects_bad_configuration() -> None:
    with pytest.raises(LinkConfigurationError):
        ActuatorChannel(16, 0.3)
    with pytest.raises(LinkConfigurationError):
        ActuatorChannel(0, -0.3)
    with pytest.raises(LinkConfigurationError):
        ActuatorChannel(0, 0.3, sign=2.0)
    with pytest.raises(LinkConfigurationError):
        ActuatorChannelMap(xi=(ActuatorChannel(1, 0.3),), eta=(ActuatorChannel(1, 0.3),))
    with pytest.raises(LinkConfigurationError):
        ActuatorChannelMap(xi=())
    with pytest.raises(LinkConfigurationError):
        ActuatorChannelMap(xi=tuple(ActuatorChannel(c, 0.3) for c in (10, 11, 12)))
    with pytest.raises(LinkConfigurationError):
        HilConfig(lockstep_timeout_s=0.0)
    with pytest.raises(LinkConfigurationError):
        HilConfig(lanes=("A", "B", "C", "D"))


def test_two_aileron_channels_are_averaged_on_the_default_px4_plane_layout() -> None:
    controls = [0.0] * 16
    controls[5], controls[6], controls[7], controls[2] = -0.25, 0.25, 0.5, -0.2
    surfaces = ActuatorChannelMap().surfaces(controls)
    assert math.degrees(surfaces.xi_rad) == pytest.approx(5.0)  # left reversed, both averaged
    assert math.degrees(surfaces.eta_rad) == pytest.approx(10.0)
    assert math.degrees(surfaces.zeta_rad) == pytest.approx(-6.0)
    controls[6] = 0.75  # one side alone moves the mean by half
    assert math.degrees(ActuatorChannelMap().surfaces(controls).xi_rad) == pytest.approx(10.0)


def test_position_gps_time_and_air_data_follow_the_flight() -> None:
    """250 m/s due north, level, at 1000 m: HIL_GPS and HIL_STATE_QUATERNION move north by
    the integrated distance, HIL_GPS carries UTC, HIL_SENSOR the ISA air data and the field."""
    utc_start = 1_700_000_000_000_000
    config = HilConfig(
        port=0,
        trim_airspeed_m_s=250.0,
        gps_rate_hz=10.0,
        origin=GeoOrigin(alt_m=1000.0),
        utc_start_usec=utc_start,
    )
    endpoint = HilEndpoint(config)
    client = socket.create_connection(endpoint.address, timeout=WAIT_S)
    level = replace(aircraft_state(), u=0.0, w=0.0, v=0.0, phi=0.0, theta=0.0, psi=0.0)
    parser = mavlink2.MAVLink(None)
    received: list[Any] = []
    try:
        assert endpoint.wait_for_autopilot(WAIT_S)
        steps = 100
        for step in range(steps + 1):
            endpoint.send_sensors([lane_sample(0)], level, step * 0.01)
        deadline = time.monotonic() + WAIT_S
        while not any(
            m.get_type() == "HIL_STATE_QUATERNION" and m.time_usec == steps * 10_000
            for m in received[-3:]
        ):
            assert time.monotonic() < deadline, "not every step arrived"
            received.extend(parser.parse_buffer(client.recv(65536)) or [])
    finally:
        client.close()
        endpoint.close()
    origin = config.origin
    north_deg_per_s = math.degrees(250.0 / EARTH_RADIUS_M)
    gps = [m for m in received if m.get_type() == "HIL_GPS"]
    assert len(gps) == 11  # every 0.1 s from t = 0
    for index, message in enumerate(gps):
        t_s = index * 0.1
        assert message.time_usec == utc_start + round(t_s * 1e6)
        assert message.lat / 1e7 == pytest.approx(origin.lat_deg + north_deg_per_s * t_s, abs=2e-7)
        assert message.lon / 1e7 == pytest.approx(origin.lon_deg, abs=2e-7)
        assert message.alt == 1_000_000 and message.vn == 25_000 and message.fix_type == 3
    last_state = [m for m in received if m.get_type() == "HIL_STATE_QUATERNION"][-1]
    assert last_state.lat / 1e7 == pytest.approx(origin.lat_deg + north_deg_per_s, abs=2e-7)
    sensor = next(m for m in received if m.get_type() == "HIL_SENSOR")
    assert (sensor.id, sensor.fields_updated) == (0, 0x1FFF)
    assert sensor.abs_pressure == pytest.approx(898.746, abs=0.01)  # ISA at 1000 m, hPa
    assert sensor.pressure_alt == pytest.approx(1000.0)
    assert sensor.temperature == pytest.approx(8.5, abs=0.01)
    assert sensor.diff_pressure == pytest.approx(0.5 * 1.11166 * 250.0**2 / 100.0, rel=1e-4)
    field = (sensor.xmag, sensor.ymag, sensor.zmag)
    assert field == pytest.approx(origin.field_ned_gauss, abs=1e-6)  # level, heading north


def test_start_up_names_a_silent_or_vanished_autopilot() -> None:
    """A client that connects and never answers: ``no reply``; one that leaves: ``no
    connection``. Either way the start-up kept stepping, never waiting on a reply."""
    for leaves in (False, True):
        endpoint = HilEndpoint(HilConfig(port=0))
        client = socket.create_connection(endpoint.address, timeout=WAIT_S)
        try:
            assert endpoint.wait_for_autopilot(WAIT_S)
            if leaves:
                client.close()
            with pytest.raises(StartUpError) as failed:
                timeouts = StartUpTimeouts(reply_s=WAIT_S if leaves else 0.2)
                start_up(endpoint, None, aircraft_state(), 0.005, timeouts)
        finally:
            client.close()
            endpoint.close()
        if leaves:
            assert str(failed.value).startswith("no connection: the autopilot disconnected")
        else:
            assert str(failed.value).startswith("no reply: no HIL_ACTUATOR_CONTROLS to ")
            assert endpoint.counters.sensor_steps >= 2 and endpoint.counters.lockstep_timeouts == 0


def test_start_up_reports_the_earliest_of_the_replies_waiting_at_its_poll() -> None:
    """Two replies already waiting when the start-up first looks: the first reply is the
    earlier one (the endpoint's latest is the other), whatever the host's speed."""
    endpoint = HilEndpoint(HilConfig(port=0))
    client = socket.create_connection(endpoint.address, timeout=WAIT_S)
    try:
        assert endpoint.wait_for_autopilot(WAIT_S)
        mav = mavlink2.MAVLink(None, srcSystem=1, srcComponent=1)
        armed = 1 | 128  # custom mode, MAV_MODE_FLAG_SAFETY_ARMED
        for time_usec in (5_000, 10_000):
            reply = mavlink2.MAVLink_hil_actuator_controls_message(time_usec, [0.0] * 16, armed, 1)
            client.sendall(reply.pack(mav))
        deadline = time.monotonic() + WAIT_S
        while endpoint.counters.replies < 2 and time.monotonic() < deadline:
            endpoint.poll()  # both taken in, as a start-up busy elsewhere would find them
        assert endpoint.latest is not None and endpoint.latest.time_usec == 10_000
        report = start_up(endpoint, None, aircraft_state(), 0.005, StartUpTimeouts())
    finally:
        client.close()
        endpoint.close()
    assert report.first_reply_time_usec == 5_000
    assert report.first_reply_step == report.armed_step == report.steps == 1
