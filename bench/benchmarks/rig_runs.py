"""Run the real rig for a benchmark: temp run folder, no zenoh, MAVLink to a local sink."""

from __future__ import annotations

import re
import socket
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from msgspec.structs import replace

from bench.paths import configs_dir
from bench.runner.run import RunOptions, run_scenario
from bench.scenario.loader import load_scenario
from bench.scenario.model import OverloadAction, RunMode

DEFAULT_SCENARIO = "triplex_pitch_sas"
MEASURED = RunOptions(report=False, force=True, on_overload=OverloadAction.CONTINUE)
"""What every benchmark run shares: no report, and a benchmark measures what the host does, so
the capacity check refuses nothing (its figures stay in the summary) and a late run flies on."""


@contextmanager
def udp_sink() -> Iterator[int]:
    """A bound 127.0.0.1 UDP socket on a free port that swallows the telemetry; yields it."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        sock.bind(("127.0.0.1", 0))
        yield int(sock.getsockname()[1])
    finally:
        sock.close()


def free_tcp_endpoint() -> str:
    """A zenoh endpoint on a 127.0.0.1 TCP port that was free a moment ago."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return f"tcp/127.0.0.1:{sock.getsockname()[1]}"


def run_rig(scenario: str | Path, mode: RunMode, duration_s: float) -> dict[str, Any]:
    """Run ``scenario`` (a shipped name or a TOML path) and return its summary."""
    loaded = load_scenario(scenario)
    with tempfile.TemporaryDirectory(prefix="hilbench-bench-") as tmp, udp_sink() as port:
        options = replace(
            MEASURED,
            mode=mode,
            duration_s=duration_s,
            out=Path(tmp) / "run",
            zenoh=False,
            mavlink_url=f"udpout:127.0.0.1:{port}",
        )
        return run_scenario(loaded, options).summary


def variant_scenario(
    folder: Path, name: str, architecture: str | None = None, rates: dict[str, int] | None = None
) -> Path:
    """Write a copy of the shipped default scenario with another architecture and/or rates."""
    text = (configs_dir() / "scenarios" / f"{DEFAULT_SCENARIO}.toml").read_text(encoding="utf-8")
    text = re.sub(r'(?m)^name = ".*"$', f'name = "{name}"', text)
    if architecture is not None:
        text = re.sub(r'(?m)^architecture = ".*"$', f'architecture = "{architecture}"', text)
    for key, value in (rates or {}).items():
        text, count = re.subn(rf"(?m)^{key} = .*$", f"{key} = {value}", text)
        if count != 1:
            raise ValueError(f"{DEFAULT_SCENARIO}.toml has no single [rates] {key} line")
    path = folder / f"{name}.toml"
    path.write_text(text, encoding="utf-8")
    return path
