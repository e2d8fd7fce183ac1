"""MAVProxy, unmodified from PyPI, connects to the vehicle telemetry as a ground station."""

from __future__ import annotations

import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
from mavlink_support import free_port, snapshot
from pymavlink.dialects.v20 import common as mavlink2

from links.mavlink import ParameterSpec, ParameterTable, TelemetryConfig, VehicleTelemetry

MAVPROXY = shutil.which("mavproxy.py") or str(Path(sys.executable).with_name("mavproxy.py"))


@pytest.mark.skipif(not Path(MAVPROXY).exists(), reason="MAVProxy not installed")
def test_mavproxy_sees_vehicle_and_attitude(tmp_path: Path) -> None:
    master_port = free_port()
    forward = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    forward.bind(("127.0.0.1", 0))
    forward.setblocking(False)
    forward_port = forward.getsockname()[1]
    proc = subprocess.Popen(
        [
            sys.executable,
            MAVPROXY,
            f"--master=udpin:127.0.0.1:{master_port}",
            f"--out=udpout:127.0.0.1:{forward_port}",
            "--daemon",
            "--non-interactive",
            f"--state-basedir={tmp_path}",
        ],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    table = ParameterTable([ParameterSpec("SAS_GQ", 0.5, 0.0, 2.0)])
    config = TelemetryConfig(url=f"udpout:127.0.0.1:{master_port}")
    telemetry = VehicleTelemetry(config, table, lambda request: True)
    decoder = mavlink2.MAVLink(None)
    seen: dict[str, object] = {}
    try:
        t0 = time.monotonic()

        def done() -> bool:
            answered = telemetry.link.counters.packets > 0
            return answered and {"HEARTBEAT", "ATTITUDE"} <= set(seen)

        while time.monotonic() - t0 < 60.0 and not done():  # MAVProxy starts slowly
            now = time.monotonic() - t0
            telemetry.poll(now)
            telemetry.publish(snapshot(now), now)
            try:
                data = forward.recv(65536)
            except BlockingIOError:
                time.sleep(0.005)
                continue
            for message in decoder.parse_buffer(data) or []:
                if message.get_srcSystem() == 1:
                    seen[message.get_type()] = message
        # MAVProxy talked back: it sends its own heartbeats and requests to the vehicle.
        inbound = telemetry.link.counters.packets
    finally:
        telemetry.close()
        forward.close()
        proc.terminate()
        output, _ = proc.communicate(timeout=10)

    assert "Detected vehicle 1:1" in output, output
    heartbeat = seen["HEARTBEAT"]
    assert heartbeat.type == mavlink2.MAV_TYPE_FIXED_WING  # type: ignore[attr-defined]
    attitude = seen["ATTITUDE"]
    expected = snapshot(0.0).attitude
    assert attitude.roll == pytest.approx(expected.phi, abs=1e-6)  # type: ignore[attr-defined]
    assert attitude.pitch == pytest.approx(expected.theta, abs=1e-6)  # type: ignore[attr-defined]
    assert inbound > 0
