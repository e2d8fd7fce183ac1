"""hilbench runs with one process per FCC lane on the zenoh CAN buses: SIGKILL and SIGSTOP of
a lane mid-run are detected, the run carries on, and no lane process outlives the bench."""

from __future__ import annotations

import json
import os
import signal
import time
from pathlib import Path

import numpy as np
import pytest
from lane_runs import options, start_bench, subscribe_when_up, untimed_failures, variant
from lane_support import process_gone

from bench.recording import read_signals
from bench.runner.run import run_scenario
from bench.scenario.loader import load_scenario


def test_shipped_scenario_detects_a_sigkilled_lane_and_flies_on(
    tmp_path: Path, endpoint: str
) -> None:
    outcome = run_scenario(load_scenario("triplex_process_lanes"), options(tmp_path, endpoint))
    summary = outcome.summary
    failed = untimed_failures(summary)
    assert not failed, failed
    assert summary["sim_time_s"] == pytest.approx(6.0, abs=1e-9)  # ran to the end
    kinds = [(e["kind"], e["lane"]) for e in summary["events"]]
    assert ("lane_failed", "B") in kinds
    assert ("lane_failed", "A") not in kinds and ("lane_failed", "C") not in kinds
    detection = summary["detection_time_s"]["B"]
    assert 0.0 < detection <= 0.25
    assert any(t["event"] == "lane_failed" for t in summary["transients"])
    assert "cpus" not in summary["timing"]  # lane processes share the CPUs with the loop
    lanes = summary["lanes"]
    assert lanes["hosting"] == "process"
    assert lanes["health"] == {"A": "healthy", "B": "failed", "C": "healthy"}
    assert lanes["returncodes"]["B"] == -signal.SIGKILL
    assert lanes["returncodes"]["A"] == 0 and lanes["returncodes"]["C"] == 0
    # commands of A and C kept arriving after B's death; B's stopped
    latency = summary["latency_us"]
    assert latency["can_A"]["n"] > 450 and latency["can_C"]["n"] > 450  # of 600 (100 Hz)
    assert latency["can_B"]["n"] < 0.7 * latency["can_A"]["n"]
    assert all(process_gone(pid) for pid in lanes["pids"].values())
    # the voted rates come from the lanes' health reports: recorded, and each one the truth
    # of the last 150 ms (the 100 ms a report may age, and the samples' way to the lane)
    # within the AHRS noise (0.06 deg/s)
    table = read_signals(outcome.folder / "signals.csv")
    voted = np.asarray(table.column("q_dps_voted"))
    truth = np.asarray(table.column("q_dps"))
    assert np.isfinite(voted).mean() > 0.9
    window = 15  # rows at 100 Hz
    errors = [
        float(np.min(np.abs(truth[i - window : i + 1] - voted[i])))
        for i in range(window, voted.size)
        if np.isfinite(voted[i])
    ]
    assert max(errors) < 0.3


def test_sigstop_is_detected_and_the_lane_stays_failed_after_sigcont(
    tmp_path: Path, endpoint: str
) -> None:
    path = variant(
        tmp_path,
        "lane_hang",
        {
            't_s = 3.0\nlane = "B"\nkind = "lane_kill"': (
                't_s = 2.0\nlane = "B"\nkind = "lane_hang"\nduration_s = 1.0'
            ),
            "duration_s = 6.0": "duration_s = 4.0",
        },
    )
    outcome = run_scenario(load_scenario(path), options(tmp_path, endpoint))
    summary = outcome.summary
    # after the hang (the power-up suspects of the first frames are not the fault's)
    kinds = [(e["kind"], e["lane"]) for e in summary["events"] if e["t_s"] >= 2.0]
    context = {key: summary[key] for key in ("sim_time_s", "events", "lanes", "timing")}
    assert ("lane_failed", "B") in kinds, context
    assert ("lane_reinstated", "B") not in kinds
    assert 0.0 < summary["detection_time_s"]["B"] <= 0.5  # 0.1 s stale + 5 frames, loaded box
    lanes = summary["lanes"]
    assert [a["action"] for a in lanes["actions"]] == ["lane_hang", "lane_resume"]
    assert lanes["health"]["B"] == "failed"  # latched: SIGCONT does not reinstate it
    assert lanes["returncodes"]["B"] == 0  # it resumed and then stopped cleanly
    # after SIGCONT its commands arrive again (about 3 of the 4 s answered)
    ratio = summary["latency_us"]["can_B"]["n"] / summary["latency_us"]["can_A"]["n"]
    assert 0.5 < ratio < 0.9


def test_no_lane_process_outlives_a_sigkilled_bench(tmp_path: Path, endpoint: str) -> None:
    path = variant(tmp_path, "bench_crash", {"duration_s = 6.0": "duration_s = 30.0"})
    bench = start_bench(path, tmp_path / "run", endpoint)
    pids: set[int] = set()
    try:
        with subscribe_when_up(endpoint, "bench_crash") as health:
            deadline = time.monotonic() + 30.0
            while len(pids) < 3 and time.monotonic() < deadline:
                for message in health.drain():
                    if message.topic == "lanes" and "pid" in message.payload:
                        pids.add(int(message.payload["pid"]))
                time.sleep(0.05)
        assert bench.stderr is not None
        assert len(pids) == 3, bench.stderr.read() if bench.poll() is not None else "no pids"
        bench.kill()  # a crash: no finally, no supervisor close
        bench.wait(10)
        deadline = time.monotonic() + 30.0
        while not all(_gone_or_zombie(pid) for pid in pids) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert all(_gone_or_zombie(pid) for pid in pids)
    finally:
        if bench.poll() is None:
            bench.kill()
            bench.wait()
        for pid in pids:
            if not _gone_or_zombie(pid):
                os.kill(pid, signal.SIGKILL)


def _gone_or_zombie(pid: int) -> bool:
    """Gone, or dead and waiting for a reaper (orphans are reaped by init, not by the test)."""
    if process_gone(pid):
        return True
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return True
    return state == "Z"


def test_sigterm_to_the_bench_stops_its_lanes_and_flushes(tmp_path: Path, endpoint: str) -> None:
    path = variant(tmp_path, "bench_term", {"duration_s = 6.0": "duration_s = 30.0"})
    bench = start_bench(path, tmp_path / "run", endpoint)
    try:
        with subscribe_when_up(endpoint, "bench_term") as health:
            seen = health.wait_for(lambda m: m.topic == "timing", 30.0)
        assert seen is not None
        bench.send_signal(signal.SIGTERM)
        _out, err = bench.communicate(timeout=60)  # lanes stopped, folder flushed
    finally:
        if bench.poll() is None:
            bench.kill()
            bench.wait()
    assert bench.returncode == 1, err
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["verdict"] == "interrupted"
    assert all(process_gone(pid) for pid in summary["lanes"]["pids"].values())


def test_a_slow_clock_and_a_late_start_are_detected(tmp_path: Path, endpoint: str) -> None:
    """B's clock at 1 % of real time sends a command every second (stale after 0.1 s); C listens
    but computes nothing for its first two seconds: both fail on missing commands.

    The silences are long against the bench's own pace: a bench running late on a slow or busy
    host (its cycles behind the lanes' wall clocks) still sees them. At 5 % (a command every
    0.2 s) a bench below half real time saw B's commands as fresh, and a 1 s late start could
    be over before a late bench's first cycles."""
    faults = (
        '[[faults]]\nt_s = 0.0\nlane = "B"\nkind = "lane_slow_clock"\nmagnitude = 0.01\n\n'
        '[[faults]]\nt_s = 2.0\nlane = "C"\nkind = "lane_late_start"\n'
    )
    path = variant(
        tmp_path,
        "slow_late",
        {
            '[[faults]]\nt_s = 3.0\nlane = "B"\nkind = "lane_kill"\n': faults,
            "duration_s = 6.0": "duration_s = 3.0",
        },
    )
    summary = run_scenario(load_scenario(path), options(tmp_path, endpoint)).summary
    failed = {e["lane"]: e["t_s"] for e in summary["events"] if e["kind"] == "lane_failed"}
    assert set(failed) == {"B", "C"}
    assert 0.0 < summary["detection_time_s"]["C"] <= 0.25  # from the start: silent from t = 0
    assert 0.0 < summary["detection_time_s"]["B"] <= 1.0
    reports = summary["lanes"]["reports"]
    assert reports["B"]["clock_rate"] == 0.01
    assert summary["lanes"]["health"]["A"] == "healthy"
