"""Serial endpoints: the vehicle telemetry over a pseudo-terminal, bytes checked by pymavlink."""

from __future__ import annotations

import os
import select
import time
import tty

from mavlink_support import snapshot
from pymavlink.dialects.v20 import common as mavlink2

from links.mavlink import ParameterSpec, ParameterTable, TelemetryConfig, VehicleTelemetry


def test_telemetry_and_parameters_over_a_serial_line() -> None:
    master, slave = os.openpty()
    tty.setraw(master)
    tty.setraw(slave)
    device = os.ttyname(slave)
    table = ParameterTable([ParameterSpec("SAS_Q_GAIN1", 0.12, 0.0, 2.0)])
    telemetry = VehicleTelemetry(
        TelemetryConfig(url=f"{device},115200", rates_hz={"HEARTBEAT": 5.0, "ATTITUDE": 20.0}),
        table,
        lambda _request: True,
    )
    ground = mavlink2.MAVLink(None, srcSystem=255, srcComponent=190)
    received: list[str] = []
    values: list[float] = []
    try:
        request = ground.param_request_read_encode(1, 1, b"SAS_Q_GAIN1", -1).pack(ground)
        os.write(master, request)
        deadline = time.monotonic() + 30.0  # the loop ends as soon as both have come
        now = 0.0
        while time.monotonic() < deadline and not (values and "ATTITUDE" in received):
            now += 0.01
            telemetry.poll(now)
            telemetry.publish(snapshot(now), now)
            while select.select([master], [], [], 0.01)[0]:
                for message in ground.parse_buffer(os.read(master, 4096)) or []:
                    received.append(message.get_type())
                    if message.get_type() == "PARAM_VALUE":
                        values.append(message.param_value)
    finally:
        telemetry.close()
        os.close(master)
        os.close(slave)
    assert "HEARTBEAT" in received
    assert "ATTITUDE" in received
    assert values and abs(values[0] - 0.12) < 1e-6
