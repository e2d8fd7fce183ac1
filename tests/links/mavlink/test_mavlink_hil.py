"""An autopilot process on the HIL endpoint: three-lane HIL_SENSOR, lockstep replies, timeouts."""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable

import pytest
from mavlink_support import ClientProcess, aircraft_state, lane_sample

from links.errors import LinkConfigurationError
from links.mavlink import (
    ActuatorChannel,
    ActuatorChannelMap,
    ActuatorReply,
    HilConfig,
    HilEndpoint,
    LockstepTimeout,
)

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
        xi=ActuatorChannel(0, 0.3),
        eta=ActuatorChannel(1, 0.4, sign=-1.0),
        zeta=ActuatorChannel(2, 0.5),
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

    # HIL_SENSOR: one per lane, ids 0..2, accel+gyro fields, SI units as sent.
    assert len(record["sensors"]) == total
    for step, sensors in enumerate(record["sensors"]):
        assert [s[1] for s in sensors] == [0, 1, 2]
        for lane, (t_usec, _, fields, gx, gy, gz, ax, ay, az) in enumerate(sensors):
            sample = lane_sample(lane)
            assert t_usec == round(step * DT_S * 1e6)
            assert fields == 0x3F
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
        ActuatorChannelMap(xi=ActuatorChannel(1, 0.3), eta=ActuatorChannel(1, 0.3))
    with pytest.raises(LinkConfigurationError):
        HilConfig(lockstep_timeout_s=0.0)
