"""The bench's own AHRS-to-command latency with its FCC lanes as processes over udp_multicast.

The shipped ``triplex_process_lanes`` scenario, without its lane kill and fault criteria and
with the CAN buses on python-can ``udp_multicast`` (one group and port per lane), runs as a
whole (``python -m bench.cli run``) under ``ip netns exec`` in a namespace made for it; the
figure is the run summary's ``latency_us``.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

from bench.errors import BenchError
from bench.netns import multicast_namespace
from bench.paths import configs_dir
from bench.runner.run import EXIT_FAIL, EXIT_PASS

PROCESS_SCENARIO = "triplex_process_lanes"
ZENOH_CAN = '[links.can]\ninterface = "zenoh"\n'
UDP_MULTICAST_CAN = """
[links.can]
interface = "udp_multicast"
channels = { A = "239.74.163.11", B = "239.74.163.12", C = "239.74.163.13" }

[links.can.lane_options]
A = { port = 43111 }
B = { port = 43112 }
C = { port = 43113 }
"""
# the namespace is fresh, so its loopback has every port free (and never the 7447 default)
ZENOH_ENDPOINT = "tcp/127.0.0.1:47447"
# lane processes start and join the groups before the run's clock starts: allow for that
STARTUP_ALLOWANCE_S = 60.0


class ProcessLaneRunError(BenchError):
    """The process-lane bench run in the namespace failed, hung, or printed no summary."""


def _drop_table(text: str, header: str) -> str:
    """``text`` without every ``header`` table (up to the next table header or the end)."""
    pattern = rf"(?ms)^{re.escape(header)}\n.*?(?=^\[|\Z)"
    stripped, count = re.subn(pattern, "", text)
    if count == 0:
        raise ValueError(f"{PROCESS_SCENARIO}.toml has no {header} table")
    return stripped


def multicast_lane_scenario(folder: Path) -> Path:
    """Write the process-lane scenario on udp_multicast, fault-free, into ``folder``."""
    text = (configs_dir() / "scenarios" / f"{PROCESS_SCENARIO}.toml").read_text(encoding="utf-8")
    if ZENOH_CAN not in text:
        raise ValueError(f"{PROCESS_SCENARIO}.toml has no zenoh [links.can] table")
    text = re.sub(r"\A(#.*\n)+", "", text.replace(ZENOH_CAN, ""))
    text = _drop_table(_drop_table(text, "[[faults]]"), "[criteria]")
    text = re.sub(r'(?m)^name = ".*"$', 'name = "bench_multicast_lanes"', text)
    text = re.sub(
        r'(?m)^description = ".*"$',
        'description = "Triplex, one process per FCC lane over udp_multicast CAN, no faults"',
        text,
    )
    path = folder / "bench_multicast_lanes.toml"
    path.write_text(text + UDP_MULTICAST_CAN, encoding="utf-8")
    return path


def multicast_lane_run(duration_s: float) -> dict[str, Any]:
    """Summary of a ``duration_s`` real-time run of that scenario in a fresh namespace."""
    with tempfile.TemporaryDirectory(prefix="hilbench-bench-lanes-") as tmp:
        scenario = multicast_lane_scenario(Path(tmp))
        with multicast_namespace(f"hilbench-lanes-{os.getpid()}") as ns:
            command = [
                "ip",
                "netns",
                "exec",
                ns,
                sys.executable,
                "-m",
                "bench.cli",
                "run",
                str(scenario),
                "--duration",
                f"{duration_s:g}",
                "--out",
                str(Path(tmp) / "run"),
                "--zenoh-endpoint",
                ZENOH_ENDPOINT,
                "--no-mavlink",
                "--no-report",
                "--json",
                # the latency is measured here, on whatever the host holds: no capacity
                # refusal, no stop when behind (the timing figures are the lateness rows')
                "--force",
                "--on-overload",
                "continue",
            ]
            try:
                result = subprocess.run(
                    command,
                    capture_output=True,
                    text=True,
                    timeout=duration_s + STARTUP_ALLOWANCE_S,
                    check=False,
                )
            except subprocess.TimeoutExpired as error:
                raise ProcessLaneRunError(f"process-lane run timed out: {error}") from error
    if result.returncode not in (EXIT_PASS, EXIT_FAIL):
        tail = result.stderr.strip()[-300:]
        raise ProcessLaneRunError(f"process-lane run exit {result.returncode}: {tail}")
    try:
        summary: dict[str, Any] = json.loads(result.stdout)
    except json.JSONDecodeError as error:
        raise ProcessLaneRunError(f"process-lane run printed no JSON summary: {error}") from error
    return summary
