"""What recording ``run.mcap`` and serving the live Foxglove view cost the run (issue 19),
each against the same run without them, alternating so a noisy stretch hits both alike:

* **lockstep CPU per simulated second** of the bench process (``summary.json``
  ``cpu_time_s`` over ``sim_time_s``), the default scenario with MCAP on against off. The
  recording process's own CPU (building the JSON, writing the file, on the other core at
  idle priority) is not the run's and is not counted.
* **real-time lateness p99** and **cycle execution p99** of the default real-time run with
  MCAP recording and the live server on against both off; the overruns of each run are in
  the notes. While a run with the server flies, a WebSocket client in a process of its own
  at idle priority, off the loop's CPU (``websockets``, where installed: the test extra),
  subscribes to every channel and counts what it receives, so the server really publishes.
"""

from __future__ import annotations

import contextlib
import importlib.util
import os
import socket
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

from msgspec.structs import replace

from bench.benchmarks.profile import BenchProfile
from bench.benchmarks.results import BenchRow, finite
from bench.benchmarks.rig_runs import DEFAULT_SCENARIO, MEASURED, udp_sink
from bench.runner.cpu_split import CpuSplit
from bench.runner.run import run_scenario
from bench.scenario.loader import load_scenario
from bench.scenario.model import RunMode

CLIENT_TIMEOUT_S = 20.0


class _Subscriber:
    """A Foxglove WebSocket client (``bench.benchmarks.foxglove_client``) in a process of
    its own, subscribed to every channel of the run's server while the run flies."""

    def __init__(self, port: int) -> None:
        self.messages = 0
        self.error: str | None = None
        self._process = subprocess.Popen(
            [sys.executable, "-m", "bench.benchmarks.foxglove_client", str(port)],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        with contextlib.suppress(AttributeError, OSError):  # a viewer must not take the core
            os.sched_setscheduler(self._process.pid, os.SCHED_IDLE, os.sched_param(0))
        split = CpuSplit.choose(None)
        if split is not None:  # off the run loop's CPU, as a viewer on another core would be
            os.sched_setaffinity(self._process.pid, split.others)

    def join(self) -> None:
        """Wait for the client to end (the server closes at the run's end); one still
        trying to connect then is stopped."""
        try:
            out, err = self._process.communicate(timeout=CLIENT_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            self._process.kill()
            self._process.communicate()
            self.error = f"not done {CLIENT_TIMEOUT_S:g} s after the run"
            return
        if self._process.returncode == 0:
            self.messages = int(out.strip())
        else:
            self.error = err.strip() or f"exit {self._process.returncode}"


def _has_websockets() -> bool:
    return importlib.util.find_spec("websockets") is not None


def _summary(
    mode: RunMode, duration_s: float, recording: bool, clients: list[_Subscriber]
) -> dict[str, Any]:
    """The default scenario (zenoh off, MAVLink to a local sink, no report) with MCAP and,
    in real time, the live server (and a client, added to ``clients``) on, or both off."""
    live = recording and mode is RunMode.REALTIME
    with tempfile.TemporaryDirectory(prefix="hilbench-bench-") as tmp, udp_sink() as port:
        live_port = _free_tcp_port() if live else None
        options = replace(
            MEASURED,
            mode=mode,
            duration_s=duration_s,
            out=Path(tmp) / "run",
            zenoh=False,
            mavlink_url=f"udpout:127.0.0.1:{port}",
            mcap=recording,
            foxglove_port=live_port,
        )
        client = _Subscriber(live_port) if live_port is not None and _has_websockets() else None
        summary = run_scenario(load_scenario(DEFAULT_SCENARIO), options).summary
        if client is not None:
            client.join()
            clients.append(client)
        return summary


def _free_tcp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        probe.bind(("127.0.0.1", 0))
        port: int = probe.getsockname()[1]
        return port


def _pairs(
    mode: RunMode, repeats: int, duration_s: float, clients: list[_Subscriber]
) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """``repeats`` pairs of runs with and without recording, the order alternating."""
    on: list[dict[str, Any]] = []
    off: list[dict[str, Any]] = []
    for repeat in range(repeats):
        for recording in (repeat % 2 == 0, repeat % 2 == 1):
            (on if recording else off).append(_summary(mode, duration_s, recording, clients))
    return on, off


def _cpu_per_sim_s(summary: dict[str, Any]) -> float:
    return finite(float(summary["cpu_time_s"]) / float(summary["sim_time_s"]))


def _timing(summaries: list[dict[str, Any]], *keys: str) -> list[float]:
    values = []
    for summary in summaries:
        value: Any = summary["timing"]
        for key in keys:
            value = value[key]
        values.append(finite(float(value)))
    return values


def measure(profile: BenchProfile) -> list[BenchRow]:
    """The three rows (module docstring), medians over the profile's repeats."""
    on, off = _pairs(RunMode.LOCKSTEP, profile.repeats, profile.lockstep_s, [])
    cpu_on = [_cpu_per_sim_s(summary) for summary in on]
    cpu_off = [_cpu_per_sim_s(summary) for summary in off]
    clients: list[_Subscriber] = []
    live_on, live_off = _pairs(
        RunMode.REALTIME, max(2, profile.realtime_repeats), profile.realtime_s, clients
    )
    late_on = _timing(live_on, "lateness_us", "p99")
    late_off = _timing(live_off, "lateness_us", "p99")
    exec_on = _timing(live_on, "execution_us", "p99")
    exec_off = _timing(live_off, "execution_us", "p99")
    overruns_on = ", ".join(str(s["timing"]["overruns"]) for s in live_on)
    overruns_off = ", ".join(str(s["timing"]["overruns"]) for s in live_off)
    cycles = round(profile.realtime_s * 1000)
    pairs = f"{len(live_on)} alternating pairs of {profile.realtime_s:g} s"
    return [
        BenchRow(
            "lockstep CPU per sim s, MCAP recording on",
            "CPU s / sim s",
            finite(statistics.median(cpu_on)),
            finite(statistics.median(cpu_off)),
            "the same run, MCAP off",
            note=f"{DEFAULT_SCENARIO} --lockstep {profile.lockstep_s:g} s, zenoh off, the bench "
            f"process only; medians of {profile.repeats} alternating pairs (on "
            f"{min(cpu_on):.3g}-{max(cpu_on):.3g}, off {min(cpu_off):.3g}-{max(cpu_off):.3g})",
        ),
        BenchRow(
            "real-time lateness p99, MCAP and live Foxglove server on",
            "us",
            finite(statistics.median(late_on)),
            finite(statistics.median(late_off)),
            "the same run, both off",
            note=f"{DEFAULT_SCENARIO} real time, {pairs}; {_clients_note(clients)}; overruns "
            f"on {overruns_on}, off {overruns_off} of {cycles} cycles each",
        ),
        BenchRow(
            "real-time cycle execution p99, MCAP and live Foxglove server on",
            "us",
            finite(statistics.median(exec_on)),
            finite(statistics.median(exec_off)),
            "the same run, both off",
            note=f"{pairs}; period 1000 us",
        ),
    ]


def _clients_note(clients: list[_Subscriber]) -> str:
    """What the WebSocket clients of the runs with the server received."""
    if not clients:
        return "no client (websockets is not installed)"
    said = [
        f"error {client.error}" if client.error else f"{client.messages:,}" for client in clients
    ]
    return f"a client subscribed to every channel received {', '.join(said)} messages"
