"""python-can's own ``can.logger`` (unmodified) records a lane bus of a running multi-process
bench through the zenoh interface, and the log decodes with the shipped DBC."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import can
import cantools
from lane_runs import start_bench, subscribe_when_up, variant

from bench.paths import configs_dir

RECORDED_BYTES = 140_000


def test_can_logger_records_lane_a_and_the_dbc_decodes_it(tmp_path: Path, endpoint: str) -> None:
    path = variant(tmp_path, "logged", {"duration_s = 6.0": "duration_s = 20.0"})
    bench = start_bench(path, tmp_path / "run", endpoint)
    log = tmp_path / "laneA.log"
    logger: subprocess.Popen[bytes] | None = None
    try:
        with subscribe_when_up(endpoint, "logged") as monitor:
            assert monitor.wait_for(lambda m: m.topic == "timing", 30.0) is not None
        logger = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "can.logger",
                "-i",
                "zenoh",
                "-c",
                "hilbench-laneA",
                "-f",
                str(log),
                "--bus-kwargs",
                f"endpoint={endpoint}",
            ],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
        )
        # record about 2 s of traffic (~1700 lines/s of ~40 bytes), however long the logger
        # took to start: a fixed sleep recorded too little on a loaded machine
        deadline = time.monotonic() + 30.0
        while time.monotonic() < deadline and logger.poll() is None:
            if log.exists() and log.stat().st_size >= RECORDED_BYTES:
                break
            time.sleep(0.1)
        logger.send_signal(signal.SIGINT)
        logger.wait(30)  # writes out what it holds
    finally:
        for process in (logger, bench):
            if process is not None and process.poll() is None:
                process.send_signal(signal.SIGTERM)
                try:
                    process.wait(15)
                except subprocess.TimeoutExpired:
                    process.kill()
                    process.wait()
    db = cantools.database.load_file(configs_dir() / "can" / "canaerospace_laneA.dbc")
    assert isinstance(db, cantools.database.can.Database)
    decoded: dict[int, int] = {}
    for message in can.LogReader(log):
        db.decode_message(message.arbitration_id, bytes(message.data))
        decoded[message.arbitration_id] = decoded.get(message.arbitration_id, 0) + 1
    # about 2 s recorded: AHRS and commands at 100 Hz (the scenario's rates), pilot at 50 Hz
    assert decoded.get(303, 0) > 100  # AHRS pitch rate from the bench
    assert decoded.get(200, 0) > 100  # lane A's eta command from its process
    assert decoded.get(400, 0) > 50  # pilot controls
