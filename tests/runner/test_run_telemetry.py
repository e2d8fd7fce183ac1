"""A run's MAVLink telemetry as a ground station receives it, in real time and in lockstep.

The loop queues each due message and sends it in the slack of the cycles: every one must still
go out, at its rate, and every bench event must still reach the ground station as STATUSTEXT.
"""

from __future__ import annotations

import json
import socket
from collections import Counter
from pathlib import Path

import pytest

from bench.paths import configs_dir
from bench.runner.run import RunOptions, run_scenario
from bench.scenario.loader import load_scenario
from bench.scenario.model import OverloadAction, RunMode
from links.mavlink.dialect import mavlink2

DURATION_S = 2.0


def _early_fault(tmp_path: Path) -> Path:
    """The gyro-hardover scenario with its fault at 0.5 s: events while the telemetry runs."""
    text = (configs_dir() / "scenarios" / "triplex_gyro_hardover.toml").read_text()
    assert "t_s = 5.0" in text
    path = tmp_path / "early_fault.toml"
    path.write_text(text.replace("t_s = 5.0", "t_s = 0.5"))
    return path


def _run_and_listen(tmp_path: Path, mode: RunMode) -> tuple[Counter[str], list[str], Path]:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as gcs:
        gcs.bind(("127.0.0.1", 0))
        gcs.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
        options = RunOptions(
            mode=mode,
            duration_s=DURATION_S,
            out=tmp_path / "run",
            zenoh=False,
            mavlink_url=f"udpout:127.0.0.1:{gcs.getsockname()[1]}",
            report=False,
            # to the end however busy the host: the messages are judged here, not the timing
            force=True,
            on_overload=OverloadAction.CONTINUE,
        )
        run_scenario(load_scenario(_early_fault(tmp_path)), options)
        gcs.setblocking(False)
        parser = mavlink2.MAVLink(None)
        counts: Counter[str] = Counter()
        texts: list[str] = []
        while True:
            try:
                datagram = gcs.recv(65536)
            except BlockingIOError:
                break
            for message in parser.parse_buffer(datagram) or []:
                counts[message.get_type()] += 1
                if message.get_type() == "STATUSTEXT":
                    texts.append(message.text)
    return counts, texts, tmp_path / "run"


@pytest.mark.parametrize(
    "mode", [RunMode.LOCKSTEP, pytest.param(RunMode.REALTIME, marks=pytest.mark.realtime)]
)
def test_every_due_message_and_event_reaches_the_ground_station(
    tmp_path: Path, mode: RunMode
) -> None:
    counts, texts, folder = _run_and_listen(tmp_path, mode)
    # 10 Hz messages: 20 in 2 s (the first is due at once), 1 Hz ones: 2
    for name in ("ATTITUDE", "ATTITUDE_QUATERNION", "HIGHRES_IMU", "SERVO_OUTPUT_RAW"):
        assert 19 <= counts[name] <= 21, (name, counts)
    assert 1 <= counts["HEARTBEAT"] <= 3
    events = [json.loads(line) for line in (folder / "events.jsonl").read_text().splitlines()]
    assert len({event["kind"] for event in events}) >= 2, events  # engaged, then the fault's
    # an event's text may take several STATUSTEXT chunks: count the first ones
    kinds = {event["kind"] for event in events}
    firsts = [text for text in texts if text.split(" ")[0] in kinds]
    assert len(firsts) == len(events), (texts, events)
    for event, text in zip(events, firsts, strict=True):
        assert text.startswith(f"{event['kind']} {event['lane']}"), (text, event)
