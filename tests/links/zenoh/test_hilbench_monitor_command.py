"""``hilbench monitor`` in its own process shows what a run publishes."""

from __future__ import annotations

import json
import signal
import subprocess
import time

from links.zenoh.monitor import MonitorPublisher


def _monitor(python: str, *args: str) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [python, "-m", "bench.cli", "monitor", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def test_monitor_prints_what_a_publisher_sends_and_stops_by_itself(
    endpoint: str, python: str
) -> None:
    with (
        MonitorPublisher("X", endpoint, max_rate_hz=0.0) as pub,
        MonitorPublisher("other", endpoint) as other,
    ):
        proc = _monitor(python, "--duration", "2", "--run", "X", "--connect", endpoint)
        try:
            i = 0
            while proc.poll() is None and i < 200:
                pub.timing({"lateness_us": {"p99": 50.0 + i}, "overruns": i})
                pub.vote("q_dps", {"voted": 0.5, "spread": 0.1})
                pub.latency("can_A", {"p50": 300, "n": i})
                pub.event({"kind": "lane_failed", "lane": "B", "i": i})
                other.timing({"from": "other run"})
                i += 1
                time.sleep(0.05)
            out, err = proc.communicate(timeout=10)
        finally:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, err
    lines = [line.split(" ", 1) for line in out.splitlines() if line.startswith("hilbench/")]
    keys = {key for key, _ in lines}
    assert {"hilbench/X/timing", "hilbench/X/vote/q_dps", "hilbench/X/latency/can_A"} <= keys
    assert "hilbench/X/events" in keys
    assert not any("/other/" in key for key in keys)  # --run X filters the other run
    events = [json.loads(payload) for key, payload in lines if key == "hilbench/X/events"]
    numbers = [e["i"] for e in events]
    assert numbers == sorted(numbers) and all(e["lane"] == "B" for e in events)


def test_monitor_once_shows_status_and_latest_values(endpoint: str, python: str) -> None:
    with MonitorPublisher("X", endpoint) as pub:
        pub.set_status({"verdict": "running", "sim_time_s": 4.0})
        proc = _monitor(python, "--once", "--run", "X", "--connect", endpoint, "--interval", "1")
        try:
            while proc.poll() is None:
                pub.vote("q_dps", {"voted": 0.25})
                time.sleep(0.1)
            out, err = proc.communicate(timeout=10)
        finally:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, err
    assert "run X:" in out and '"verdict"="running"' in out
    assert "[vote]" in out and "q_dps" in out


def test_monitor_without_a_bench_gives_up_after_its_duration(endpoint: str, python: str) -> None:
    proc = _monitor(python, "--duration", "1", "--connect", endpoint)
    _, err = proc.communicate(timeout=15)
    assert proc.returncode == 1
    assert "waiting for a bench" in err
    assert f"no bench answered at {endpoint}" in err


def test_monitor_once_without_a_bench_gives_up_by_itself(endpoint: str, python: str) -> None:
    proc = _monitor(python, "--once", "--connect", endpoint)
    try:
        _, err = proc.communicate(timeout=30)  # ONCE_WAIT_S, plus start-up
    finally:
        proc.kill()
        proc.wait()
    assert proc.returncode == 1
    assert f"no bench answered at {endpoint}" in err


def test_ctrl_c_exits_zero(endpoint: str, python: str) -> None:
    with MonitorPublisher("X", endpoint):
        proc = _monitor(python, "--connect", endpoint)
        try:
            assert proc.stderr is not None
            assert "connected to" in proc.stderr.readline()
            proc.send_signal(signal.SIGINT)
            proc.communicate(timeout=10)
        finally:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0


def test_terminal_view_groups_latest_values_and_recent_events() -> None:
    from bench.commands.monitor import render
    from links.zenoh.monitor import MonitorMessage

    def msg(topic: str, name: str | None, payload: dict[str, object]) -> MonitorMessage:
        key = "/".join(p for p in ("hilbench", "R", topic, name) if p)
        return MonitorMessage(key, "R", topic, name, dict(payload), 0.0)

    latest = {
        m.key: m
        for m in (
            msg("timing", None, {"overruns": 3}),
            msg("vote", "q_dps", {"voted": 1.5}),
            msg("lanes", "B", {"state": "failed"}),
        )
    }
    events = [msg("events", None, {"i": i}) for i in range(20)]
    view = render(latest, events, {"R": {"verdict": "running"}}).splitlines()
    assert view[0] == 'run R: "verdict"="running"'
    assert view.index("[timing]") < view.index("[vote]") < view.index("[lanes]")
    assert '  R q_dps: "voted"=1.5' in view
    assert '  R events: "i"=19' in view and '  R events: "i"=11' not in view  # last 8 only
    assert render({}, [], {}) == "no monitor data yet"
