"""Helpers of the lane-run tests: scenario variants in tmp_path, quick real-time options."""

from __future__ import annotations

import socket
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from lane_support import free_tcp_port

from bench.paths import configs_dir
from bench.runner.run import RunOptions
from bench.runner.verdict import TIMING_CRITERIA
from bench.scenario.model import OverloadAction
from links.errors import LinkConfigurationError
from links.zenoh.monitor import MonitorSubscriber

SHIPPED = configs_dir() / "scenarios" / "triplex_process_lanes.toml"


def free_udp_port() -> int:
    """A UDP port on 127.0.0.1 that was free a moment ago."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind(("127.0.0.1", 0))
        port: int = sock.getsockname()[1]
    return port


def variant(tmp_path: Path, name: str, replace: dict[str, str], extra: str = "") -> Path:
    """The shipped process-lane scenario with text replaced and TOML appended, in tmp_path."""
    text = SHIPPED.read_text()
    for old, new in replace.items():
        assert old in text, old
        text = text.replace(old, new)
    path = tmp_path / f"{name}.toml"
    path.write_text(text.replace('name = "triplex_process_lanes"', f'name = "{name}"') + extra)
    return path


def bench_command(path: Path, out: Path, endpoint: str) -> list[str]:
    """``hilbench run`` of scenario ``path`` into ``out``, zenoh on ``endpoint``, as a command;
    flown to the end whatever the host's speed, as :func:`options` says."""
    return [
        sys.executable,
        "-m",
        "bench.cli",
        "run",
        str(path),
        "--out",
        str(out),
        "--zenoh-endpoint",
        endpoint,
        "--no-mavlink",
        "--no-report",
        "--json",
        "--force",
        "--on-overload",
        "continue",
    ]


def start_bench(path: Path, out: Path, endpoint: str) -> subprocess.Popen[bytes]:
    """The bench as its own process (stdout discarded, stderr kept for failure messages)."""
    return subprocess.Popen(
        bench_command(path, out, endpoint), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
    )


def subscribe_when_up(endpoint: str, run: str, timeout_s: float = 30.0) -> MonitorSubscriber:
    """A monitor subscriber on ``endpoint``, retried until the bench listens there."""
    deadline = time.monotonic() + timeout_s
    while True:
        try:
            return MonitorSubscriber(endpoint, run=run)
        except LinkConfigurationError:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.2)


def options(tmp_path: Path, endpoint: str) -> RunOptions:
    """Real time as the scenario says, zenoh on ``endpoint``, MAVLink to a free port, no report;
    flown to the end whatever the host's speed (no capacity refusal, no stop when behind): these
    tests judge what the lanes do, the timing criteria judge the host."""
    return RunOptions(
        out=tmp_path / "run",
        zenoh_endpoint=endpoint,
        mavlink_url=f"udpout:127.0.0.1:{free_udp_port()}",
        report=False,
        force=True,
        on_overload=OverloadAction.CONTINUE,
    )


def untimed_failures(summary: dict[str, Any]) -> list[dict[str, Any]]:
    """The failed criteria other than the timing ones (which judge the host, not the lanes);
    raises if the run was not judged on timing at all."""
    criteria = summary["criteria"]
    assert any(c["name"] in TIMING_CRITERIA for c in criteria), criteria
    return [c for c in criteria if not c["passed"] and c["name"] not in TIMING_CRITERIA]


__all__ = [
    "SHIPPED",
    "bench_command",
    "free_tcp_port",
    "free_udp_port",
    "options",
    "start_bench",
    "subscribe_when_up",
    "untimed_failures",
    "variant",
]
