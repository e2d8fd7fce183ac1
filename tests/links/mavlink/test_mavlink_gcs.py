"""A ground-station client in another process: rates, parameters, SAS commands, failures."""

from __future__ import annotations

import json
import time
from collections.abc import Callable

from mavlink_support import ClientProcess, snapshot

from links.mavlink import (
    FailureInjectionRequest,
    FailureType,
    FailureUnit,
    ParameterSpec,
    ParameterTable,
    SasEngageRequest,
    TelemetryConfig,
    VehicleRequest,
    VehicleTelemetry,
)

RATES_HZ = {"HEARTBEAT": 1.0, "ATTITUDE": 20.0, "HIGHRES_IMU": 25.0, "SERVO_OUTPUT_RAW": 10.0}

GCS_SCRIPT = """
conn = mavutil.mavlink_connection("udpin:127.0.0.1:0", source_system=255, source_component=190)
print(conn.port.getsockname()[1], flush=True)
conn.wait_heartbeat(timeout=30)
arrivals = {}
start = time.monotonic() + 0.3
end = start + 3.5
while time.monotonic() < end:
    m = conn.recv_match(blocking=True, timeout=0.05)
    if m is None or time.monotonic() < start or m.get_srcSystem() != 1:
        continue
    arrivals.setdefault(m.get_type(), []).append(time.monotonic())
rates = {k: (len(v) - 1) / (v[-1] - v[0]) for k, v in arrivals.items() if len(v) > 1}

def wait(kind, cond=lambda m: True, timeout=30.0):
    t_end = time.monotonic() + timeout
    while time.monotonic() < t_end:
        m = conn.recv_match(type=kind, blocking=True, timeout=0.1)
        if m is not None and cond(m):
            return m
    return None

def param(name):
    m = wait("PARAM_VALUE", lambda m: m.param_id == name)
    return None if m is None else [m.param_value, m.param_index, m.param_count]

out = {"rates": rates}
conn.mav.param_request_read_send(1, 1, b"SAS_GQ", -1)
out["read"] = param("SAS_GQ")
conn.mav.param_set_send(1, 1, b"SAS_GQ", 0.75, mavutil.mavlink.MAV_PARAM_TYPE_REAL32)
out["set"] = param("SAS_GQ")
conn.mav.param_set_send(1, 1, b"SAS_GQ", 99.0, mavutil.mavlink.MAV_PARAM_TYPE_REAL32)
out["refused"] = param("SAS_GQ")
conn.mav.param_request_list_send(1, 1)
out["list"] = sorted(
    wait("PARAM_VALUE", lambda m, i=i: m.param_index == i).param_id for i in range(2)
)

def command(cmd, *params):
    p = list(params) + [0.0] * (7 - len(params))
    conn.mav.command_long_send(1, 1, cmd, 0, *p)
    m = wait("COMMAND_ACK", lambda m: m.command == cmd)
    return None if m is None else m.result

out["engage"] = command(176, 1, 1)
hb = wait("HEARTBEAT", lambda m: m.get_srcSystem() == 1 and m.custom_mode == 1)
out["engaged_heartbeat"] = None if hb is None else [hb.custom_mode, hb.system_status]
out["disengage"] = command(176, 1, 0)
hb = wait("HEARTBEAT", lambda m: m.get_srcSystem() == 1 and m.custom_mode == 0)
out["disengaged_heartbeat"] = None if hb is None else [hb.custom_mode, hb.system_status]
out["bad_mode"] = command(176, 1, 7)
out["inject"] = command(420, 0, 2, 2)
out["inject_all"] = command(420, 1, 7, 0)
out["inject_bad_lane"] = command(420, 0, 2, 9)
out["inject_bad_unit"] = command(420, 4, 1, 1)
out["unknown"] = command(31000)
out["interval"] = command(511, 30, 200000)
conn.mav.command_long_send(1, 1, 510, 0, 30, 0, 0, 0, 0, 0, 0)
mi = wait("MESSAGE_INTERVAL", lambda m: m.message_id == 30)
out["get_interval"] = None if mi is None else mi.interval_us
out["request"] = command(512, 74)
out["vfr"] = wait("VFR_HUD") is not None
conn.mav.timesync_send(0, 123456)
ts = wait("TIMESYNC", lambda m: m.ts1 == 123456)
out["timesync"] = None if ts is None else ts.tc1
print(json.dumps(out), flush=True)
"""


def test_ground_station_process_sees_rates_parameters_and_commands(
    client: Callable[..., ClientProcess],
) -> None:
    gcs = client(GCS_SCRIPT)
    port = int(gcs.read_line())
    table = ParameterTable(
        [ParameterSpec("SAS_GQ", 0.5, 0.0, 2.0), ParameterSpec("SAS_GP", 0.3, 0.0, 2.0)]
    )
    requests: list[VehicleRequest] = []
    sas = [False]

    def decide(request: VehicleRequest) -> bool:
        requests.append(request)
        if isinstance(request, SasEngageRequest):
            sas[0] = request.engage
        return True

    config = TelemetryConfig(url=f"udpout:127.0.0.1:{port}", rates_hz=RATES_HZ)
    telemetry = VehicleTelemetry(config, table, decide)
    try:
        t0 = time.monotonic()
        while gcs.proc.poll() is None and time.monotonic() - t0 < 120.0:  # ends with the client
            now = time.monotonic() - t0
            telemetry.poll(now)
            telemetry.publish(snapshot(now, sas=sas[0]), now)
            time.sleep(0.002)
        result = json.loads(gcs.finish())
    finally:
        telemetry.close()

    for name in ("HEARTBEAT", "ATTITUDE", "HIGHRES_IMU", "SERVO_OUTPUT_RAW"):
        measured = result["rates"][name]
        assert abs(measured - RATES_HZ[name]) <= 0.2 * RATES_HZ[name], (name, measured)
    assert result["read"] == [0.5, 0, 2]
    assert result["set"][0] == 0.75
    assert result["refused"][0] == 0.75  # old value echoed
    assert table.value("SAS_GQ") == 0.75
    assert [(c.name, c.old, c.new) for c in table.take_changes()] == [("SAS_GQ", 0.5, 0.75)]
    assert result["list"] == ["SAS_GP", "SAS_GQ"]

    accepted, denied, unsupported = 0, 2, 3
    assert result["engage"] == accepted
    assert result["engaged_heartbeat"] == [1, 4]  # custom mode SAS, MAV_STATE_ACTIVE
    assert result["disengage"] == accepted
    assert result["disengaged_heartbeat"] == [0, 3]  # MAV_STATE_STANDBY
    assert result["bad_mode"] == denied
    assert result["inject"] == accepted
    assert result["inject_all"] == accepted
    assert result["inject_bad_lane"] == denied
    assert result["inject_bad_unit"] == denied  # GPS: the AHRS lanes have no GPS fault hook
    assert result["unknown"] == unsupported
    assert result["interval"] == accepted
    assert result["get_interval"] == 200000
    assert result["request"] == accepted and result["vfr"]
    assert result["timesync"] > 0
    assert requests == [
        SasEngageRequest(True),
        SasEngageRequest(False),
        FailureInjectionRequest(FailureUnit.SENSOR_GYRO, FailureType.STUCK, 1),
        FailureInjectionRequest(FailureUnit.SENSOR_ACCEL, FailureType.INTERMITTENT, None),
    ]
    assert telemetry.scheduler.interval_s("ATTITUDE") == 0.2
