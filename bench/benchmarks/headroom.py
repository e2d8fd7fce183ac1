"""Real-time headroom of the default scenario (issue 15), each figure against a baseline of
the same run:

* **CPU per simulated second**, the whole rig (``triplex_pitch_sas`` in lockstep with its
  defaults: recording, CAN logs, zenoh and MAVLink on) against **raw virtual**: python-can's
  ``virtual`` bus carrying the same traffic with ``can.Message`` and no bench code. Three lane
  channels, each with one bench bus and three reader buses (one per FCC lane); per 5 ms FCC
  frame the bench bus of each channel sends 10 AHRS frames, every reader drains its queue,
  each channel's own FCC lane sends 3 command frames on its reader bus, then the bench buses
  and the readers drain again: 7 800 sends and 23 400 deliveries per simulated second.
  Target: at most 0.5 x raw.
* **Execution time p99** of the default real-time run's cycles over its 1 ms period.
  Target: at most 40 %.
* **Time to the first cycle** of ``hilbench run`` (the default real-time job, its warm-up and
  capacity check included) against the time a process takes to import the wire libraries
  (numpy, python-can, pymavlink, zenoh) alone, with the parts of them the bench cannot do
  without: pymavlink's MAVLink 2 dialect (``mavutil`` alone loads only MAVLink 1's, and the
  bench speaks 2) and numpy's random generators (the sensor noise); ``WIRE_IMPORTS``. The
  bare packages are timed too, for the row's note. Both are the process's age read the same way
  (``bench.runner.process_age``), at the first cycle and right after the imports: timing the
  importing process from outside would add its exit (about 35 ms with zenoh and numpy
  loaded) to the baseline alone. Target: at most 1.5 x. Both run with Python's bytecode
  cache on (in a folder of the benchmark's own, warmed by a first run of each that is not
  counted), as on a user's machine: with ``PYTHONDONTWRITEBYTECODE`` set, every start would
  recompile the bench's modules (about 0.2 s here) while the installed libraries keep
  theirs.

Runs alternate with their baselines, so a noisy stretch of the machine hits both alike.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import can
from msgspec.structs import replace

from bench.benchmarks.profile import BenchProfile
from bench.benchmarks.results import BenchRow, finite
from bench.benchmarks.rig_runs import DEFAULT_SCENARIO, MEASURED, free_tcp_endpoint, udp_sink
from bench.runner.run import run_scenario
from bench.scenario.loader import load_scenario
from bench.scenario.model import RunMode

CPU_TARGET = 0.5
LOAD_TARGET = 0.40
STARTUP_TARGET = 1.5
STARTUP_PAIRS_PER_REPEAT = 3
"""Start-up pairs are cheap (about a second) and their spread wide (0.42-0.60 s for the
same code within a minute): three per repeat steady the medians."""
LANES = 3
AHRS_FRAMES = 10
COMMAND_FRAMES = 3
FCC_HZ = 200
WIRE_IMPORTS = (
    "import numpy, numpy.random, can, pymavlink.mavutil, pymavlink.dialects.v20.common, zenoh"
)
"""The start-up baseline: the wire libraries as the bench needs them (module docstring)."""
BARE_WIRE_IMPORTS = "import numpy, can, pymavlink.mavutil, zenoh"


def raw_virtual_cpu_per_sim_s(sim_s: float, tag: str) -> float:
    """CPU seconds per simulated second of the raw ``virtual`` traffic (module docstring)."""
    channels = [f"hilbench-bench-headroom-{tag}-{lane}" for lane in range(LANES)]
    bench = [can.Bus(interface="virtual", channel=channel) for channel in channels]
    readers = [
        [can.Bus(interface="virtual", channel=channel) for _ in range(LANES)]
        for channel in channels
    ]
    frame = can.Message(arbitration_id=300, is_extended_id=False, data=bytes(8))
    every = [*bench, *(reader for group in readers for reader in group)]
    try:
        start = time.process_time()
        for _ in range(round(sim_s * FCC_HZ)):
            for bus in bench:
                for _ in range(AHRS_FRAMES):
                    bus.send(frame)
            _drain(every[LANES:])
            for channel, group in enumerate(readers):
                own = group[channel]
                for _ in range(COMMAND_FRAMES):
                    own.send(frame)
            _drain(every)
        return (time.process_time() - start) / sim_s
    finally:
        for bus in every:
            bus.shutdown()


def _drain(buses: list[can.BusABC]) -> None:
    for bus in buses:
        while bus.recv(0.0) is not None:
            pass


def raw_virtual_traffic_per_sim_s() -> tuple[int, int]:
    """Sends and deliveries per simulated second of the raw baseline (7 800, 23 400)."""
    sends = FCC_HZ * LANES * (AHRS_FRAMES + COMMAND_FRAMES)
    deliveries = FCC_HZ * LANES * (AHRS_FRAMES * LANES + COMMAND_FRAMES * LANES)
    return sends, deliveries


def rig_summary(mode: RunMode, duration_s: float) -> dict[str, object]:
    """The default scenario with its defaults (zenoh on a free loopback port, MAVLink to a
    local sink, recording and CAN logs on), no report."""
    with tempfile.TemporaryDirectory(prefix="hilbench-bench-") as tmp, udp_sink() as port:
        options = replace(
            MEASURED,
            mode=mode,
            duration_s=duration_s,
            out=Path(tmp) / "run",
            zenoh_endpoint=free_tcp_endpoint(),
            mavlink_url=f"udpout:127.0.0.1:{port}",
        )
        return run_scenario(load_scenario(DEFAULT_SCENARIO), options).summary


def wire_imports_s(env: dict[str, str], imports: str = WIRE_IMPORTS) -> float:
    """Seconds from the start of a fresh process to the end of its ``imports``, read by the
    process itself as the run reads its start-up (``process_age_s``)."""
    script = (
        f"{imports}\nfrom bench.runner.process_age import process_age_s\nprint(process_age_s())"
    )
    done = subprocess.run(
        [sys.executable, "-c", script],
        check=True,
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
    )
    return float(done.stdout)


def bytecode_env(cache: Path) -> dict[str, str]:
    """This process's environment with the bytecode cache on, kept in ``cache``."""
    env = {key: value for key, value in os.environ.items() if key != "PYTHONDONTWRITEBYTECODE"}
    env["PYTHONPYCACHEPREFIX"] = str(cache)
    return env


def first_cycle_s(env: dict[str, str]) -> float:
    """Seconds from the start of a ``hilbench run`` process to its first real-time cycle, as
    its summary reports it (``startup_s``)."""
    with tempfile.TemporaryDirectory(prefix="hilbench-bench-") as tmp, udp_sink() as port:
        out = Path(tmp) / "run"
        command = [
            sys.executable,
            "-m",
            "bench.cli",
            "run",
            "--duration",
            "0.01",
            "--no-report",
            "--out",
            str(out),
            "--zenoh-endpoint",
            free_tcp_endpoint(),
            "--mavlink-url",
            f"udpout:127.0.0.1:{port}",
        ]
        subprocess.run(command, capture_output=True, timeout=300, env=env)
        summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
        return float(summary["startup_s"])


def measure(profile: BenchProfile) -> list[BenchRow]:
    """The three headroom rows (module docstring), medians over the profile's repeats."""
    rig_cpu: list[float] = []
    raw_cpu: list[float] = []
    for repeat in range(profile.repeats):
        for rig_first in (repeat % 2 == 0, repeat % 2 == 1):
            if rig_first:
                rig_cpu.append(_cpu_per_sim_s(profile.lockstep_s))
            else:
                raw_cpu.append(raw_virtual_cpu_per_sim_s(profile.lockstep_s, str(repeat)))
    loads: list[float] = []
    executions: list[float] = []
    overruns: list[int] = []
    for _ in range(profile.realtime_repeats):
        summary = rig_summary(RunMode.REALTIME, profile.realtime_s)
        timing = summary["timing"]
        assert isinstance(timing, dict)
        loads.append(finite(float(timing["load"]["p99"])))
        executions.append(float(timing["execution_us"]["p99"]))
        overruns.append(int(timing["overruns"]))
    starts: list[float] = []
    imports: list[float] = []
    bare_imports: list[float] = []
    with tempfile.TemporaryDirectory(prefix="hilbench-bench-pyc-") as cache:
        env = bytecode_env(Path(cache))
        first_cycle_s(env)  # fills the bytecode cache; not counted
        wire_imports_s(env)
        for repeat in range(STARTUP_PAIRS_PER_REPEAT * profile.repeats):
            for bench_first in (repeat % 2 == 0, repeat % 2 == 1):
                if bench_first:
                    starts.append(first_cycle_s(env))
                else:
                    imports.append(wire_imports_s(env))
                    bare_imports.append(wire_imports_s(env, BARE_WIRE_IMPORTS))
    cpu, raw = statistics.median(rig_cpu), statistics.median(raw_cpu)
    load = statistics.median(loads)
    start, wire = statistics.median(starts), statistics.median(imports)
    bare = statistics.median(bare_imports)
    sends, deliveries = raw_virtual_traffic_per_sim_s()
    return [
        BenchRow(
            "lockstep CPU per sim s, whole rig (defaults)",
            "CPU s / sim s",
            finite(cpu),
            finite(raw),
            "raw virtual, same traffic",
            f"<= {CPU_TARGET:g} x raw",
            cpu <= CPU_TARGET * raw,
            f"triplex_pitch_sas --lockstep, recording, CAN logs, zenoh and MAVLink on; raw: "
            f"{sends:,} sends and {deliveries:,} deliveries per sim s on virtual with "
            f"can.Message; medians of {profile.repeats}, alternating "
            f"(rig {min(rig_cpu):.3g}-{max(rig_cpu):.3g}, raw {min(raw_cpu):.3g}-"
            f"{max(raw_cpu):.3g})",
        ),
        BenchRow(
            "real-time cycle execution p99 / period (1 kHz)",
            "%",
            finite(100.0 * load),
            100.0,
            "the period",
            f"<= {LOAD_TARGET:.0%}",
            load <= LOAD_TARGET,
            f"default run, {profile.realtime_s:g} s x {profile.realtime_repeats}; execution p99 "
            f"{statistics.median(executions):.0f} us; overruns "
            f"{', '.join(str(count) for count in overruns)} of "
            f"{round(profile.realtime_s * 1000)} cycles",
        ),
        BenchRow(
            "time to the first cycle, hilbench run",
            "s",
            finite(start),
            finite(wire),
            "importing numpy, can, pymavlink, zenoh as the bench needs them",
            f"<= {STARTUP_TARGET:g} x",
            start <= STARTUP_TARGET * wire,
            f"the default real-time job from process start to its first cycle (warm-up and "
            f"capacity check included) against a process from its start to the end of "
            f"`{WIRE_IMPORTS}`, both read by the process itself; the bare packages "
            f"(`{BARE_WIRE_IMPORTS}`) {bare:.3g} s, {start / bare:.2f}x; bytecode cache on, "
            f"medians of {len(starts)}, alternating",
        ),
    ]


def _cpu_per_sim_s(sim_s: float) -> float:
    summary = rig_summary(RunMode.LOCKSTEP, sim_s)
    return finite(float(summary["cpu_time_s"]) / float(summary["sim_time_s"]))  # type: ignore[arg-type]
