"""An autopilot that behaves like PX4 on the HIL link (``px4_like_autopilot.py``: pymavlink
only, its own process) against the bench: start-up, arming, the stock SITL plane's output
layout, fixed sensor ids, and what happens when it cannot arm or disarms."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from lane_runs import free_tcp_port, free_udp_port, options, untimed_failures

from bench.lanes.hil_factory import ExternalFccError
from bench.recording import read_signals
from bench.runner.run import run_scenario
from bench.scenario.loader import load_scenario
from links.mavlink.dialect import mavlink2
from links.mavlink.hil import HilConfig, HilEndpoint
from plant.state import AhrsSample, AircraftState, Surfaces

HERE = Path(__file__).parent
PEER = HERE / "px4_like_autopilot.py"
GAIN = 0.12
BIAS_DEG = 0.5
ROLL_DEG = 0.3
REPLY_AFTER = 40
FCC_DT_US = 5000
WAIT_S = 60.0
"""Bound on waits for the peer process (reached only when something is broken)."""

SCENARIO = """
name = "{name}"
aircraft = "combat_book"
mode = "realtime"
duration_s = {duration}
seed = 5

[redundancy]
architecture = "simplex"
lanes = "external"

[links.can]
interface = "zenoh"

[links.mavlink]
hil_enabled = true
hil_port = {hil_port}
command_url = "udpin:127.0.0.1:{api_port}"
{extra}

[fcc.laws.pitch]
gain = 0.12
authority_deg = 2.0

[[inputs]]
axis = "pitch"
kind = "doublet"
start_s = 0.5
duration_s = 0.5
amplitude_deg = 1.0

[criteria]
forbid_events = ["lane_failed", "reversion_manual"]
"""


class Peer:
    """The PX4-like autopilot process on free ports, and what it printed when it ended."""

    def __init__(self, *extra: str) -> None:
        self.hil_port, self.api_port = free_tcp_port(), free_udp_port()
        self.proc = subprocess.Popen(
            [
                sys.executable,
                str(PEER),
                "--hil-port",
                str(self.hil_port),
                "--api-port",
                str(self.api_port),
                "--reply-after",
                str(REPLY_AFTER),
                "--gain",
                str(GAIN),
                "--bias-deg",
                str(BIAS_DEG),
                "--roll-deg",
                str(ROLL_DEG),
                *extra,
            ],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )

    def scenario(self, tmp_path: Path, name: str, duration: float, extra: str = "") -> Path:
        path = tmp_path / f"{name}.toml"
        text = SCENARIO.format(
            name=name,
            duration=duration,
            hil_port=self.hil_port,
            api_port=self.api_port,
            extra=extra,
        )
        path.write_text(text)
        return path

    def report(self) -> dict[str, Any]:
        """Its report, once the bench closed the link (or told to stop)."""
        if self.proc.poll() is None:
            self.proc.terminate()
        out, err = self.proc.communicate(timeout=WAIT_S)
        assert self.proc.returncode in (0, -15), err
        report: dict[str, Any] = json.loads(out.splitlines()[-1])
        return report

    def kill(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.communicate()


def test_the_bench_arms_it_and_flies_the_pitch_sas_through_the_px4_plane_outputs(
    tmp_path: Path, endpoint: str
) -> None:
    peer = Peer()
    try:
        outcome = run_scenario(
            load_scenario(peer.scenario(tmp_path, "px4_flight", 2.0)), options(tmp_path, endpoint)
        )
        report = peer.report()
    finally:
        peer.kill()
    summary = outcome.summary
    failed = untimed_failures(summary)
    assert not failed, failed
    hil = summary["lanes"]["hil"]
    assert hil["replies"] > 250 and hil["disarmed_replies"] == 0  # of 400 steps
    assert report["armed"] and report["arm_requests"] >= 1 and report["dropped"] == 0
    # the start-up free-ran until the first reply, which answered the step REPLY_AFTER
    # after the peer's first sensor data with the peer's own clock, then until armed
    start = hil["start_up"]
    first_time = (REPLY_AFTER + 1) * FCC_DT_US
    assert start["first_reply_time_usec"] == report["first_reply_usec"] == first_time
    assert REPLY_AFTER + 1 <= start["first_reply_step"] <= start["armed_step"] == start["steps"]
    assert start["scenario_start_usec"] == (start["steps"] + 1) * FCC_DT_US
    assert start["wall_s"] > 0 and start["arm_requests"] == report["arm_requests"]
    # the peer's clock stepped once per bench step, from the start-up on
    assert report["steps"] >= start["steps"] + 300
    # the surfaces followed its outputs: elevator on output 8, ailerons on 6 and 7 combined
    signals = read_signals(outcome.folder / "signals.csv")
    late = signals.column("t_s") > 0.3
    expected = BIAS_DEG - GAIN * signals.column("q_dps_A")[late]
    eta_cmd = signals.column("eta_cmd_deg")[late]
    assert np.nanmedian(np.abs(eta_cmd - expected)) < 0.05
    assert np.nanmedian(eta_cmd) > 0.3  # the bias arrived: the autopilot's commands applied
    assert np.nanmedian(signals.column("xi_cmd_deg")[late]) == pytest.approx(ROLL_DEG, abs=0.01)
    assert summary["latency_us"]["can_A"]["n"] > 0


def test_without_magnetometer_and_barometer_it_stays_disarmed_and_the_run_fails(
    tmp_path: Path, endpoint: str
) -> None:
    peer = Peer()
    extra = "hil_mag = false\nhil_baro = false\narm_timeout_s = 2.0"
    try:
        scenario = load_scenario(peer.scenario(tmp_path, "px4_no_mag", 1.0, extra))
        with pytest.raises(ExternalFccError) as failed:
            run_scenario(scenario, options(tmp_path, endpoint))
        report = peer.report()
    finally:
        peer.kill()
    message = str(failed.value)
    assert "links.mavlink: not armed" in message and "MAV_MODE_FLAG_SAFETY_ARMED" in message
    assert "TEMPORARILY_REJECTED" in message and "Compass Sensor 0 missing" in message
    assert not report["armed"] and report["arm_requests"] >= 1 and report["answers"] > 0
    mag_or_baro = 0b111000000 | 0b1101000000000
    assert all(fields & mag_or_baro == 0 for _, _, fields in report["sensors"])
    assert {fields for _, sensor_id, fields in report["sensors"] if sensor_id == 0} == {0x43F}


def test_a_disarm_in_flight_fails_the_lane(tmp_path: Path, endpoint: str) -> None:
    peer = Peer("--disarm-after", "120")  # 0.6 s after arming, all zeros without the bit
    try:
        outcome = run_scenario(
            load_scenario(peer.scenario(tmp_path, "px4_disarm", 1.5)), options(tmp_path, endpoint)
        )
        report = peer.report()
    finally:
        peer.kill()
    summary = outcome.summary
    assert report["armed"]
    assert summary["lanes"]["hil"]["disarmed_replies"] > 0
    assert summary["lanes"]["health"]["A"] == "failed"
    failed = {c["name"] for c in summary["criteria"] if not c["passed"]}
    assert "forbid_event:lane_failed" in failed  # the output monitor failed the silent lane
    assert summary["verdict"] == "fail" and outcome.exit_code == 1


def _sample(lane: str, step: int) -> AhrsSample:
    return AhrsSample(
        lane, step, 0.0, 0.0, 0.01, 0.0, 0.0, 0.0, -9.8, 0.0, 0.0, 0.0, 0.0, (1.0, 0, 0, 0)
    )


STILL = AircraftState(
    0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -9.8, 1.0, Surfaces()
)


def test_a_lane_dropout_keeps_the_sensor_ids_and_the_clock() -> None:
    peer = Peer("--reply-after", "1000")  # a silent autopilot: only what it receives counts
    hil = HilEndpoint(HilConfig(host="127.0.0.1", port=peer.hil_port, trim_airspeed_m_s=250.0))
    patterns = ["ABC", "AC", "BC", "C", "ABC"]
    try:
        assert hil.wait_for_autopilot(WAIT_S)
        deadline = time.monotonic() + WAIT_S
        while hil.counters.ignored < 2:  # its HEARTBEAT and SET_MESSAGE_INTERVAL: it is up
            assert time.monotonic() < deadline, "the peer never spoke"
            hil.poll()
            time.sleep(0.01)
        for step, lanes in enumerate(patterns, start=1):
            hil.send_sensors([_sample(lane, step) for lane in lanes], STILL, step * 0.005)
        # what a fourth lane would send: the peer drops it whole, as PX4 does
        hil.link.send(mavlink2.MAVLink_hil_sensor_message(1, *[0.0] * 13, 0x3F, 3))
        hil.close()  # the peer ends when the link closes
        report = peer.report()
    finally:
        hil.close()
        peer.kill()
    by_step: dict[int, list[tuple[int, int]]] = {}
    for t_usec, sensor_id, fields in report["sensors"]:
        by_step.setdefault(t_usec, []).append((sensor_id, fields))
    assert by_step.pop(1) == [(3, 0x3F)]  # sent last, stamped 1 us: its own "step"
    full = {0: 0x1FFF, 1: 0x1BFF, 2: 0x3F}  # PX4 SensorSource bits per id
    assert list(by_step.values()) == [
        [(0, full[0]), (1, full[1]), (2, full[2])],
        [(0, full[0]), (2, full[2])],  # B silent: C keeps id 2
        [(0, 0), (1, full[1]), (2, full[2])],  # A silent: id 0 still steps the clock
        [(0, 0), (2, full[2])],
        [(0, full[0]), (1, full[1]), (2, full[2])],
    ]
    assert report["steps"] == len(patterns) and report["dropped"] == 1
