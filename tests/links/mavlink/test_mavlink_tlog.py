"""Everything both endpoints send and receive lands in one ``.tlog`` that mavlogdump.py reads."""

from __future__ import annotations

import json
import shutil
import socket
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

from mavlink_support import aircraft_state, lane_sample, snapshot
from pymavlink.dialects.v20 import common as mavlink2

from links.mavlink import (
    ActuatorReply,
    HilConfig,
    HilEndpoint,
    ParameterSpec,
    ParameterTable,
    TelemetryConfig,
    TlogWriter,
    VehicleTelemetry,
)

MAVLOGDUMP = shutil.which("mavlogdump.py") or str(Path(sys.executable).with_name("mavlogdump.py"))
LONG_TEXT = "lane B failed: gyro stuck at 0.35 rad/s, voter excluded it; SAS stays engaged on A+C"


def test_tlog_holds_every_message_sent_and_received(tmp_path: Path) -> None:
    path = tmp_path / "mavlink.tlog"
    tlog = TlogWriter(path)
    gcs = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    gcs.bind(("127.0.0.1", 0))
    gcs.settimeout(2.0)
    table = ParameterTable([ParameterSpec("SAS_GQ", 0.5, 0.0, 2.0)])
    telemetry = VehicleTelemetry(
        TelemetryConfig(url=f"udpout:127.0.0.1:{gcs.getsockname()[1]}"),
        table,
        lambda request: True,
        tlog=tlog,
    )
    hil = HilEndpoint(HilConfig(port=0, gps_rate_hz=10.0), tlog=tlog)
    autopilot = socket.create_connection(hil.address)
    encoder = mavlink2.MAVLink(None, srcSystem=255, srcComponent=190)
    try:
        for i in range(30):
            now = i * 0.05
            telemetry.publish(snapshot(now), now)
            telemetry.poll(now)
        _, vehicle_address = gcs.recvfrom(65536)
        for message in (
            mavlink2.MAVLink_param_request_read_message(1, 1, b"SAS_GQ", -1),
            mavlink2.MAVLink_command_long_message(1, 1, 176, 0, 1, 1, 0, 0, 0, 0, 0),
            mavlink2.MAVLink_timesync_message(0, 42),
        ):
            gcs.sendto(message.pack(encoder), vehicle_address)
        deadline = time.monotonic() + 30.0
        while telemetry.link.counters.packets < 3 and time.monotonic() < deadline:
            telemetry.poll(2.0)
            time.sleep(0.005)
        telemetry.statustext(4, "SAS engaged")
        telemetry.statustext(2, LONG_TEXT)
        assert hil.wait_for_autopilot(30.0)
        reply = mavlink2.MAVLink_hil_actuator_controls_message(0, [0.2] * 16, 0, 1)
        autopilot.sendall(reply.pack(encoder))
        result = hil.step_lockstep([lane_sample(i) for i in range(3)], aircraft_state(), 0.0)
        assert isinstance(result, ActuatorReply)
    finally:
        telemetry.close()
        hil.close()
        telemetry.close()
        gcs.close()
        autopilot.close()
        tlog.close()
        tlog.close()

    recorded = tlog.packets
    assert recorded == (
        telemetry.link.sent
        + telemetry.link.counters.packets
        + hil.link.sent
        + hil.link.counters.packets
    )
    dump = subprocess.run(
        [sys.executable, MAVLOGDUMP, "--format", "json", str(path)],
        capture_output=True,
        text=True,
        timeout=30,
        check=True,
    )
    entries = [json.loads(line) for line in dump.stdout.splitlines() if line.startswith("{")]
    types = Counter(entry["meta"]["type"] for entry in entries)
    assert sum(types.values()) == recorded
    expected = {
        "HEARTBEAT", "SYS_STATUS", "ATTITUDE", "ATTITUDE_QUATERNION", "HIGHRES_IMU", "VFR_HUD",
        "SERVO_OUTPUT_RAW", "STATUSTEXT", "PARAM_REQUEST_READ", "PARAM_VALUE", "COMMAND_LONG",
        "COMMAND_ACK", "TIMESYNC", "HIL_SENSOR", "HIL_STATE_QUATERNION", "HIL_GPS",
        "HIL_ACTUATOR_CONTROLS",
    }  # fmt: skip
    assert set(types) == expected
    assert types["HIL_SENSOR"] == 3
    assert types["TIMESYNC"] == 2  # request in, answer out
    chunks = [e["data"] for e in entries if e["meta"]["type"] == "STATUSTEXT" and e["data"]["id"]]
    assert "".join(c["text"] for c in sorted(chunks, key=lambda c: c["chunk_seq"])) == LONG_TEXT
