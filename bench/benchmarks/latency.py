"""Row 3: AHRS sample to surface command latency, raw round trips, and FCC compute time.

In process the rig's figure is ``summary["latency_us"]`` of the real-time run (bench clock
at send and at receive); the baseline is a ping-pong between two ``virtual`` bus objects.
A second in-process pair runs the default scenario with its plant at the FCC rate, so that
AHRS out, the three lanes and the commands back all happen in one cycle, against the same
traffic on raw ``virtual`` buses with no bench code: 3 x 10 AHRS frames to the FCC side,
each lane answering 3 frames, the bench reading the 9 (the transport's own cost for one
FCC frame of this topology).
Across processes the figure is the same summary of a run with each FCC lane in its own process
over ``udp_multicast`` inside a network namespace (``process_latency.py``); the baseline is a
raw two-process ``udp_multicast`` ping-pong in another namespace.
"""

from __future__ import annotations

import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import can
import numpy as np

from bench.benchmarks.process_latency import PROCESS_SCENARIO, multicast_lane_run
from bench.benchmarks.profile import BenchProfile
from bench.benchmarks.results import BenchRow, finite, skipped
from bench.benchmarks.rig_runs import DEFAULT_SCENARIO, run_rig, variant_scenario
from bench.benchmarks.synthetic import synthetic_sample
from bench.errors import BenchError
from bench.fcc.config import load_fcc_config
from bench.fcc.lane import FccLane
from bench.netns import NetnsUnavailableError, multicast_namespace
from bench.runner.frame_schedule import FrameSchedule
from bench.scenario.loader import load_scenario
from bench.scenario.model import RunMode
from links.can.canaerospace import CanFrame
from plant.state import Surfaces

LATENCY_FACTOR = 1.5
WARMUP = 50


def virtual_round_trips(count: int) -> list[float]:
    """Round trips (us): bus A sends, bus B receives and replies, A receives."""
    channel = f"hilbench-bench-pingpong-{os.getpid()}"
    ping = can.Bus(interface="virtual", channel=channel)
    pong = can.Bus(interface="virtual", channel=channel)
    request = can.Message(arbitration_id=0x100, is_extended_id=False, data=bytes(8))
    rtts: list[float] = []
    try:
        for index in range(count + WARMUP):
            start = time.perf_counter()
            ping.send(request)
            received = pong.recv(1.0)
            if received is None:
                raise RuntimeError("virtual ping lost")
            pong.send(can.Message(arbitration_id=0x101, is_extended_id=False, data=received.data))
            if ping.recv(1.0) is None:
                raise RuntimeError("virtual pong lost")
            if index >= WARMUP:
                rtts.append((time.perf_counter() - start) * 1e6)
    finally:
        ping.shutdown()
        pong.shutdown()
    return rtts


LANES = ("A", "B", "C")
AHRS_FRAMES = 10
COMMAND_FRAMES = 3


def virtual_frame_exchanges(count: int) -> list[float]:
    """Wall time (us) of one FCC frame's traffic on raw ``virtual`` buses, no bench code.

    As in the rig, per lane one channel with the bench's bus and the FCC side's (shared by
    the inline lanes). The bench sends ten frames on each channel; each lane in turn drains
    the FCC-side buses and sends three frames on its own channel; the bench then reads its
    three buses. The frames are the bench's ``CanFrame`` (cheap deep copy): the bus at its
    best.
    """
    tag = f"hilbench-bench-exchange-{os.getpid()}"
    bench = {ch: can.Bus(interface="virtual", channel=f"{tag}-{ch}") for ch in LANES}
    fcc_side = {ch: can.Bus(interface="virtual", channel=f"{tag}-{ch}") for ch in LANES}
    frame = CanFrame(arbitration_id=300, is_extended_id=False, data=bytes(8))
    command = CanFrame(arbitration_id=200, is_extended_id=False, data=bytes(8))
    times: list[float] = []
    try:
        for index in range(count + WARMUP):
            start = time.perf_counter()
            for bus in bench.values():
                for _ in range(AHRS_FRAMES):
                    bus.send(frame)
            for lane in LANES:
                for bus in fcc_side.values():
                    while bus.recv(0.0) is not None:
                        pass
                for _ in range(COMMAND_FRAMES):
                    fcc_side[lane].send(command)
            for bus in bench.values():
                while bus.recv(0.0) is not None:
                    pass
            if index >= WARMUP:
                times.append((time.perf_counter() - start) * 1e6)
    finally:
        for bus in [*bench.values(), *fcc_side.values()]:
            bus.shutdown()
    return times


def fcc_step_times(count: int) -> list[float]:
    """Wall time (us) of ``FccLane.step`` for lane A of the default triplex on synthetic data."""
    scenario = load_scenario("triplex_pitch_sas")
    config = load_fcc_config(scenario.fcc, scenario.path, scenario.architecture)
    lane = FccLane("A", config, 1.0 / scenario.rates.fcc_hz)
    rng = np.random.default_rng(1)
    inputs = [
        {name: synthetic_sample(name, seq, rng) for name in ("A", "B", "C")}
        for seq in range(count + WARMUP)
    ]
    pilot = Surfaces()
    times: list[float] = []
    for seq, samples in enumerate(inputs):
        start = time.perf_counter()
        lane.step(samples, pilot, 20_000.0, seq * 0.005)
        if seq >= WARMUP:
            times.append((time.perf_counter() - start) * 1e6)
    return times


def _in_namespace(module: str, count: int) -> Any:
    """Run ``python -m module count`` in a fresh multicast namespace; its JSON output."""
    with multicast_namespace(f"hilbench-bench-{os.getpid()}") as ns:
        command = ["ip", "netns", "exec", ns, sys.executable, "-m", module, str(count)]
        result = subprocess.run(command, capture_output=True, text=True, timeout=120, check=False)
    if result.returncode != 0:
        raise NetnsUnavailableError(f"{module} failed: {result.stderr.strip()[-300:]}")
    return json.loads(result.stdout)


def multicast_round_trips(count: int) -> list[float]:
    """Raw two-process round trips (us) over ``udp_multicast`` inside a fresh namespace."""
    values: list[float] = _in_namespace("bench.benchmarks.multicast_pingpong", count)
    return values


def multicast_frame_exchanges(count: int) -> dict[str, list[float]]:
    """Per lane, raw four-process round trips (us) of the rig's traffic (``multicast_exchange``)."""
    values: dict[str, list[float]] = _in_namespace("bench.benchmarks.multicast_exchange", count)
    return values


def _median_p50(summaries: list[dict[str, Any]], key: str) -> float:
    """The median over runs of the median over lanes of each lane's p50 in ``key``."""
    per_run = [
        [float(lane["p50"]) for lane in summary.get(key, {}).values() if lane["n"]]
        for summary in summaries
    ]
    medians = [statistics.median(lanes) for lanes in per_run if lanes]
    return statistics.median(medians) if medians else math.nan


def measure(profile: BenchProfile, realtime_summaries: list[dict[str, Any]]) -> list[BenchRow]:
    """In-process latency vs raw virtual RTT, raw multicast RTT, FCC compute time."""
    fcc_us = statistics.median(fcc_step_times(profile.codec_count))
    raw = virtual_round_trips(profile.pingpong_count)
    raw_p50, raw_p99 = (float(v) for v in np.percentile(raw, [50.0, 99.0]))
    applied_p50 = _median_p50(realtime_summaries, "latency_applied_us")
    received_p50 = _median_p50(realtime_summaries, "latency_us")
    received_p99 = statistics.median(
        max(float(lane["p99"]) for lane in summary["latency_us"].values())
        for summary in realtime_summaries
    )
    allowed = LATENCY_FACTOR * raw_p50 + fcc_us
    same_traffic = statistics.median(virtual_frame_exchanges(profile.pingpong_count))
    manager_cycle = _manager_cycle()
    beyond = _beyond_schedule(realtime_summaries)
    rows = [
        BenchRow(
            "latency AHRS->command applied p50, in process (virtual)",
            "us",
            finite(applied_p50),
            finite(raw_p50),
            "raw ping-pong",
            f"<= 1.5 x raw + FCC = {allowed:.0f} us",
            applied_p50 <= allowed,
            "summary latency_applied_us of the real-time run, median over lanes: sample sent "
            "to command taken by the redundancy manager, which runs at cycle "
            f"{manager_cycle} of the {manager_cycle + 1}-cycle FCC frame; "
            f"{_traffic_note(same_traffic, allowed, 'virtual')}",
        ),
        BenchRow(
            "latency AHRS->command received p50, in process (virtual)",
            "us",
            finite(received_p50),
            finite(raw_p50),
            "raw ping-pong",
            note=(
                "summary latency_us, median over lanes: sample sent to command back at the "
                "bench; lane i computes at cycle 1+i of the FCC frame (the staggered schedule "
                "that keeps each 1 ms cycle short), so 1-3 ms of it is schedule, not transport "
                f"or compute; per lane p50 minus that offset: {beyond}"
            ),
        ),
        BenchRow(
            "latency AHRS->command received p99, in process (virtual)",
            "us",
            finite(received_p99),
            finite(raw_p99),
            "raw ping-pong p99",
        ),
        BenchRow("FCC lane compute (FccLane.step)", "us", finite(fcc_us)),
        _same_cycle(profile, same_traffic),
    ]
    rows.extend(_across_processes(profile, fcc_us))
    return rows


def _manager_cycle() -> int:
    """The cycle of the default scenario's FCC frame in which the manager applies commands."""
    rates = load_scenario(DEFAULT_SCENARIO).rates
    return FrameSchedule.of(rates, ()).manager_phase


def _beyond_schedule(summaries: list[dict[str, Any]]) -> str:
    """Each lane's median p50 less the cycles the staggered frame makes it wait (us)."""
    rates = load_scenario(DEFAULT_SCENARIO).rates
    cycle_us = 1e6 / rates.plant_hz
    parts = []
    for index, key in enumerate(summaries[0]["latency_us"] if summaries else ()):
        p50s = [float(s["latency_us"][key]["p50"]) for s in summaries if s["latency_us"][key]["n"]]
        if p50s:
            beyond = statistics.median(p50s) - (1 + index) * cycle_us
            parts.append(f"{key.removeprefix('can_')} {beyond:.0f}")
    return ", ".join(parts) + " us"


def _traffic_note(same_traffic_us: float, allowed_us: float, interface: str) -> str:
    """Whether the raw transport alone, carrying the rig's traffic, fits the target."""
    verdict = "above" if same_traffic_us > allowed_us else "within"
    return (
        f"the rig's traffic alone on raw {interface} (30 AHRS frames out, 3 command frames "
        f"back per lane, no bench code) takes {same_traffic_us:.0f} us, {verdict} the "
        f"{allowed_us:.0f} us the target allows"
    )


def _same_cycle(profile: BenchProfile, raw: float) -> BenchRow:
    """The default scenario with the plant at the FCC rate (everything in one cycle)."""
    with tempfile.TemporaryDirectory(prefix="hilbench-bench-latency-") as tmp:
        path = variant_scenario(Path(tmp), "bench_same_cycle", rates={"plant_hz": 200})
        summary = run_rig(path, RunMode.REALTIME, profile.process_lanes_s)
    bench_p50 = _median_p50([summary], "latency_us")
    applied_p50 = _median_p50([summary], "latency_applied_us")
    return BenchRow(
        "latency AHRS->command received p50, FCC in the AHRS cycle (plant 200 Hz)",
        "us",
        finite(bench_p50),
        finite(raw),
        "same traffic, raw virtual",
        note=(
            f"{DEFAULT_SCENARIO} with plant_hz = 200, {profile.process_lanes_s:g} s real time; "
            "baseline: 30 AHRS frames out, each lane sends 3, bench reads 9; applied by the "
            f"manager in the same cycle: p50 {applied_p50:.0f} us"
        ),
    )


def _across_processes(profile: BenchProfile, fcc_us: float) -> list[BenchRow]:
    """The process-lane bench over udp_multicast against the raw two-process round trip,
    and against the rig's own traffic between four raw processes."""
    name = "latency across processes, applied p50 (udp_multicast, netns)"
    same_name = "latency across processes, received p50 vs the same traffic raw (udp_multicast)"

    def both_skipped(reason: str) -> list[BenchRow]:
        return [skipped(name, "us", reason), skipped(same_name, "us", reason)]

    try:
        multicast = multicast_round_trips(profile.pingpong_count)
    except NetnsUnavailableError as error:
        return both_skipped("no ip netns" if "no ip netns" in str(error) else str(error))
    exchange_error = ""
    try:
        exchange = multicast_frame_exchanges(profile.pingpong_count)
    except NetnsUnavailableError as error:
        exchange = {}
        exchange_error = " ".join(str(error).split())
    try:
        summary = multicast_lane_run(profile.process_lanes_s)
    except BenchError as error:
        return both_skipped("process-lane run failed: " + " ".join(str(error).split()))
    lanes = {lane: stats for lane, stats in summary["latency_us"].items() if stats["n"]}
    if not lanes:
        return both_skipped("process-lane run received no commands")
    raw_p50 = float(np.percentile(multicast, 50.0))
    bench_p50 = _median_p50([summary], "latency_us")
    bench_p99 = max(float(stats["p99"]) for stats in lanes.values())
    applied_p50 = _median_p50([summary], "latency_applied_us")
    allowed = LATENCY_FACTOR * raw_p50 + fcc_us
    plant_hz = load_scenario(PROCESS_SCENARIO).rates.plant_hz
    per_lane = ", ".join(f"{lane} {float(stats['p50']):.0f}" for lane, stats in lanes.items())
    verdict = "" if summary["verdict"] == "pass" else f"; run verdict {summary['verdict']}"
    if exchange:
        same_traffic = statistics.median(statistics.median(times) for times in exchange.values())
        traffic = "; " + _traffic_note(same_traffic, allowed, "udp_multicast")
        same_row = BenchRow(
            same_name,
            "us",
            finite(bench_p50),
            finite(same_traffic),
            "raw 4-process exchange p50",
            note=(
                "baseline: a raw bench-side process sends 10 frames on each lane's bus, "
                "three raw lane processes each read all 30 and answer 3 on their own bus; "
                "p50 median over lanes ("
                + ", ".join(
                    f"{lane} {statistics.median(times):.0f}" for lane, times in exchange.items()
                )
                + " us); back to back, no bench code"
            ),
        )
    else:
        traffic = ""
        same_row = skipped(same_name, "us", f"raw exchange failed: {exchange_error}")
    main_row = BenchRow(
        name,
        "us",
        finite(applied_p50),
        finite(raw_p50),
        "raw 2-process ping-pong p50",
        f"<= 1.5 x raw + FCC = {allowed:.0f} us",
        applied_p50 <= allowed,
        "summary latency_applied_us, median over lanes (taken by the manager once per FCC "
        f"frame); received p50 per lane ({per_lane}), p99 {finite(bench_p99):.0f} us "
        "(worst lane); "
        f"{profile.process_lanes_s:g} s run of {PROCESS_SCENARIO} on udp_multicast, no faults; "
        f"lanes step on their inputs' arrival; 2 cores shared by 4 processes; the bench "
        f"waits for the commands between its {1e3 / plant_hz:g} ms cycles{verdict}{traffic}",
    )
    return [main_row, same_row]
