"""Real-time runs: wall-clock tracking, zenoh monitoring from another process, interruption."""

from __future__ import annotations

import json
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import can
import pytest

from bench.paths import configs_dir
from bench.recording.readers import read_signals
from bench.runner.run import WARM_UP_S, RunOptions, run_scenario
from bench.runner.verdict import TIMING_CRITERIA
from bench.scenario.loader import load_scenario
from bench.scenario.model import OverloadAction, RunMode

HILBENCH = [sys.executable, "-m", "bench.cli"]
TO_THE_END = {"force": True, "on_overload": OverloadAction.CONTINUE}
"""Run options of the tests that judge what a real-time run does, not how well this host keeps
its deadlines (the timing criteria and ``hilbench bench`` do that): no capacity refusal and no
stop when behind, so a slow or busy host flies the whole run, late."""
TO_THE_END_ARGS = ["--force", "--on-overload", "continue"]


def monitored_scenario(tmp_path: Path) -> Path:
    """The gyro-hardover scenario in real time, shortened, fault early, no pilot input."""
    text = (configs_dir() / "scenarios" / "triplex_gyro_hardover.toml").read_text()
    text = text.replace('name = "triplex_gyro_hardover"', 'name = "monitored"')
    text = text.replace('mode = "lockstep"', 'mode = "realtime"')
    text = text.replace("duration_s = 10.0", "duration_s = 3.0")
    text = text.replace("t_s = 5.0", "t_s = 1.5")
    text = text.replace("amplitude_deg = 1.0", "amplitude_deg = 0.0")
    path = tmp_path / "monitored.toml"
    path.write_text(text)
    return path


@pytest.mark.realtime
def test_realtime_run_tracks_the_wall_clock(tmp_path: Path, free_port: Callable[..., int]) -> None:
    scenario = load_scenario("triplex_pitch_sas")
    options = RunOptions(
        mode=RunMode.REALTIME,
        duration_s=3.0,
        out=tmp_path / "rt",
        zenoh_endpoint=f"tcp/127.0.0.1:{free_port()}",
        mavlink_url=f"udpout:127.0.0.1:{free_port(socket.SOCK_DGRAM)}",
        report=False,
        **TO_THE_END,
    )
    summary = run_scenario(scenario, options).summary
    assert summary["mode"] == "realtime"
    assert summary["sim_time_s"] == pytest.approx(3.0, abs=1e-9)
    timing = summary["timing"]
    assert timing["cycles"] == 3000
    # paced by the wall clock whatever the host's speed: never ahead of it (a loop that did
    # not wait would fly the 3000 cycles in a fraction of the time), and behind it at the end
    # by no more than the lateness it reports (absolute deadlines: a late cycle is caught up,
    # not added to the schedule). How close a host keeps to its deadlines is judged by the
    # run's timing criteria and measured by `hilbench bench --only lateness`, not here.
    lateness = timing["lateness_us"]
    wall, sim = summary["wall_time_s"], summary["sim_time_s"]
    start_slack_s = 0.05  # the loop's clock starts a moment before the wall time is taken
    assert sim - start_slack_s < wall <= sim + lateness["max"] * 1e-6 + start_slack_s
    assert 0.0 < summary["cpu_time_s"] < 4.0 * wall
    # the CPU time covers at least the cycles' own work (half of them took the median or more)
    cycle_cpu_s = 0.5 * timing["cycles"] * timing["execution_cpu_us"]["p50"] * 1e-6
    assert summary["cpu_time_s"] >= cycle_cpu_s > 0.0
    assert 0.0 <= lateness["p50"] <= lateness["p99"] <= lateness["max"]
    assert lateness["max"] > 0.0  # a real clock is never exactly on time
    assert isinstance(timing["overruns"], int)
    assert 0 <= timing["overruns_machine"] <= timing["overruns"] <= timing["cycles"]
    for link, stats in summary["latency_us"].items():
        applied = summary["latency_applied_us"][link]
        assert stats["n"] > 0 and stats["p50"] > 0.0
        assert applied["n"] > 0 and applied["p50"] > stats["p50"]  # the manager comes last


MONITOR_WAIT_S = 30.0
"""Upper bound of the wait for the monitor's lines after the run (reached only on failure)."""


def _payloads(lines: list[str], key: str) -> list[dict[str, Any]]:
    """The JSON payloads of the monitor's ``<key> <json>`` lines for ``key``, in order."""
    return [json.loads(line.split(" ", 1)[1]) for line in lines if line.startswith(f"{key} ")]


def _monitor_saw_the_run(lines: list[str]) -> bool:
    """Every topic the test looks for, B's failure and lane A's applied latency are there."""
    keys = {line.split(" ", 1)[0] for line in lines if line.startswith("hilbench/")}
    topics = ("timing", "vote/q", "events", "transients", "lanes/B", "latency/can_A")
    if not {f"hilbench/monitored/{topic}" for topic in topics} <= keys:
        return False
    events = _payloads(lines, "hilbench/monitored/events")
    latency = _payloads(lines, "hilbench/monitored/latency/can_A")
    return any(e["kind"] == "lane_failed" and e["lane"] == "B" for e in events) and any(
        m["applied_n"] > 0 for m in latency
    )


@pytest.mark.realtime
def test_monitor_in_another_process_sees_timing_votes_events_transients(
    tmp_path: Path, free_port: Callable[..., int]
) -> None:
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    # no --duration: it watches until the test has seen the run in its output (or the bound
    # passed), then gets Ctrl-C, however long the run took on this host
    monitor = subprocess.Popen(
        [*HILBENCH, "monitor", "--run", "monitored", "--connect", endpoint],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    lines: list[str] = []

    def read_lines() -> None:
        assert monitor.stdout is not None
        for line in monitor.stdout:  # the monitor flushes each batch of lines it prints
            lines.append(line.rstrip("\n"))

    reader = threading.Thread(target=read_lines, daemon=True)
    reader.start()
    try:
        options = RunOptions(
            out=tmp_path / "run",
            zenoh_endpoint=endpoint,
            mavlink_url=f"udpout:127.0.0.1:{free_port(socket.SOCK_DGRAM)}",
            report=False,
            **TO_THE_END,  # the fault at 1.5 s is flown however late the host runs
        )
        time.sleep(1.0)  # let the monitor process start; it waits for the bench either way
        outcome = run_scenario(load_scenario(monitored_scenario(tmp_path)), options)
        # what the monitor shows is checked here; the timing criteria judge the host
        failed = [
            c
            for c in outcome.summary["criteria"]
            if not c["passed"] and c["name"] not in TIMING_CRITERIA
        ]
        assert not failed, failed
        deadline = time.monotonic() + MONITOR_WAIT_S
        while not _monitor_saw_the_run(list(lines)) and time.monotonic() < deadline:
            time.sleep(0.05)
        monitor.send_signal(signal.SIGINT)  # Ctrl-C: exits 0
        monitor.wait(30)
        reader.join(10)  # the rest of its output, to the end of the pipe
        assert monitor.stderr is not None
        err = monitor.stderr.read()  # connection progress only: small
    finally:
        monitor.kill()
        monitor.wait()
    assert monitor.returncode == 0, err
    keys = [line.split(" ", 1)[0] for line in lines if line.startswith("hilbench/")]
    assert "hilbench/monitored/timing" in keys, err
    assert "hilbench/monitored/vote/q" in keys
    assert "hilbench/monitored/events" in keys
    assert "hilbench/monitored/transients" in keys
    assert "hilbench/monitored/lanes/B" in keys
    events = _payloads(lines, "hilbench/monitored/events")
    assert any(e["kind"] == "lane_failed" and e["lane"] == "B" for e in events)
    latency = _payloads(lines, "hilbench/monitored/latency/can_A")
    assert latency and latency[-1]["applied_n"] > 0
    assert latency[-1]["applied_p50_us"] > latency[-1]["p50_us"] > 0.0


@pytest.mark.realtime
@pytest.mark.parametrize("stop", [signal.SIGINT, signal.SIGTERM])
def test_interrupted_run_leaves_a_complete_folder(
    tmp_path: Path, stop: signal.Signals, free_port: Callable[..., int]
) -> None:
    out = tmp_path / "cut"
    process = subprocess.Popen(
        [
            *HILBENCH,
            "run",
            "triplex_pitch_sas",
            "--realtime",
            "--out",
            str(out),
            "--no-zenoh",
            "--no-report",
            "--mavlink-url",
            f"udpout:127.0.0.1:{free_port(socket.SOCK_DGRAM)}",
            *TO_THE_END_ARGS,  # still running when the signal comes, however slow the host
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    signals_csv = out / "signals.csv"
    deadline = time.monotonic() + 20.0
    while time.monotonic() < deadline:
        if signals_csv.exists() and signals_csv.stat().st_size > 20_000:
            break
        time.sleep(0.1)
    process.send_signal(stop)
    process.communicate(timeout=30)
    assert process.returncode == 1
    summary = json.loads((out / "summary.json").read_text())
    assert summary["verdict"] == "interrupted"
    assert 0.0 < summary["sim_time_s"] < 20.0
    lines = signals_csv.read_text().splitlines()
    width = len(lines[0].split(","))
    assert len(lines) > 10
    assert all(len(line.split(",")) == width for line in lines)
    # rows wait for slack time before they are written: none may be lost at the interrupt
    last_row_t_s = float(lines[-1].split(",")[0])
    assert summary["sim_time_s"] - 0.01 - 1e-9 <= last_row_t_s <= summary["sim_time_s"] + 1e-9
    for line in (out / "events.jsonl").read_text().splitlines():
        json.loads(line)
    frames = list(can.LogReader(out / "can-A.log"))
    assert frames and all(frame.dlc == 8 for frame in frames)
    # nor may a frame: lane A's bus carries 10 AHRS and 3 command frames per 5 ms FCC frame
    expected = 13 * 200 * summary["sim_time_s"]
    assert abs(len(frames) - expected) <= 2 * 13, (len(frames), expected)


@pytest.mark.realtime
@pytest.mark.parametrize("warm_up", [True, False])
def test_the_warm_up_runs_before_a_realtime_run_and_leaves_nothing_in_its_outputs(
    tmp_path: Path, free_port: Callable[..., int], warm_up: bool
) -> None:
    scenario = load_scenario("triplex_pitch_sas")
    out = tmp_path / "rt"
    options = RunOptions(
        mode=RunMode.REALTIME,
        duration_s=0.5,
        out=out,
        zenoh=False,
        mavlink_url=f"udpout:127.0.0.1:{free_port(socket.SOCK_DGRAM)}",
        report=False,
        warm_up=warm_up,
        **TO_THE_END,
    )
    summary = run_scenario(scenario, options).summary
    expected = round(WARM_UP_S * scenario.rates.plant_hz) if warm_up else 0
    assert summary["timing"]["warm_up_cycles"] == expected
    assert summary["timing"]["cycles"] == 500
    # lane A's bus holds the run's frames only: 10 AHRS frames in each of the 100 FCC
    # frames, and lane A's 3 command frames
    assert len(list(can.LogReader(out / "can-A.log"))) == 100 * (10 + 3)
    times = read_signals(out / "signals.csv").column("t_s")
    assert times.size == 50
    assert times[0] == pytest.approx(1.0 / scenario.rates.record_hz)
