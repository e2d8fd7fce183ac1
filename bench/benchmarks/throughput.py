"""Row 1: lockstep speed of the default triplex scenario and the CAN frames it moves.

The baseline is a raw python-can ``virtual`` loop with the rig's topology: per lane one
channel with two bus objects, the bench's and the FCC side's (the inline lanes share one
receiving bus per channel, ``bench.lanes.inline_lane``), so each frame sent is delivered
once; the same number of frames is sent in bursts of ten and drained. A test checks the
rig's channels against ``RECEIVERS_PER_FRAME``. The loop runs twice: with plain
``can.Message`` frames (the issue's baseline) and with the bench's ``CanFrame`` (same
fields, cheaper deep copy, so the bus itself moves more); the faster one sets the bound.
A fourth row runs the same traffic through the bench's codecs as well
(``bench.benchmarks.wire_floor``): the most any bench with this wire can reach; a fifth
times the models alone (``bench.benchmarks.models_floor``), so the two together show what
the frame-rate target leaves for the rest.
"""

from __future__ import annotations

import itertools
import statistics
import time

import can

from bench.benchmarks.models_floor import models_only_ms_per_sim_s
from bench.benchmarks.profile import BenchProfile
from bench.benchmarks.results import BenchRow, finite
from bench.benchmarks.rig_runs import DEFAULT_SCENARIO, run_rig
from bench.benchmarks.wire_floor import wire_only_speed
from bench.scenario.model import RunMode
from links.can.canaerospace import CanFrame

LANES = 3
RECEIVERS_PER_FRAME = 1
BURST = 10
SPEED_TARGET = 20.0
FRAME_RATE_TARGET = 0.70


def raw_virtual_frame_rate(
    frames: int, tag: str, frame_type: type[can.Message] = can.Message
) -> float:
    """Frames/s of a bare send/recv loop moving ``frames`` frames with the rig's fan-out.

    ``frame_type`` is plain ``can.Message`` (what a python-can user sends) or the bench's
    ``CanFrame``, whose cheaper deep copy makes the ``virtual`` bus itself faster.
    """
    channels = [f"hilbench-bench-raw-{tag}-{lane}" for lane in range(LANES)]
    groups = [
        [can.Bus(interface="virtual", channel=ch) for _ in range(RECEIVERS_PER_FRAME + 1)]
        for ch in channels
    ]
    message = frame_type(arbitration_id=300, is_extended_id=False, data=bytes(8))
    try:
        start = time.perf_counter()
        sent = 0
        for buses in itertools.cycle(groups):
            if sent >= frames:
                break
            sender, receivers = buses[0], buses[1:]
            burst = min(BURST, frames - sent)
            for _ in range(burst):
                sender.send(message)
            for receiver in receivers:
                while receiver.recv(0.0) is not None:
                    pass
            sent += burst
        return frames / (time.perf_counter() - start)
    finally:
        for bus in itertools.chain.from_iterable(groups):
            bus.shutdown()


def measure(profile: BenchProfile) -> list[BenchRow]:
    """Median sim speed and frame rate over the profile's repeats, raw loop interleaved.

    A third row divides the raw loop's rate by the frames the scenario moves per simulated
    second: the speed the ``virtual`` bus alone would allow if the bench did nothing else,
    which bounds the first row whatever the bench's own code costs.
    """
    speeds: list[float] = []
    rates: list[tuple[float, float, float]] = []
    frames_per_sim_s: list[float] = []
    wire: list[tuple[float, float]] = []
    models: list[float] = []
    for repeat in range(profile.repeats):
        summary = run_rig(DEFAULT_SCENARIO, RunMode.LOCKSTEP, profile.lockstep_s)
        wall = float(summary["wall_time_s"])
        speeds.append(finite(float(summary["sim_time_s"]) / wall))
        frames = int(summary["can"]["frames_sent"]) + int(summary["can"]["frames_received"])
        frames_per_sim_s.append(frames / float(summary["sim_time_s"]))
        rates.append(
            (
                frames / wall,
                raw_virtual_frame_rate(frames, f"{repeat}m"),
                raw_virtual_frame_rate(frames, f"{repeat}f", CanFrame),
            )
        )
        wire.append(wire_only_speed(profile.lockstep_s))
        models.append(models_only_ms_per_sim_s(profile.lockstep_s))
    speed = statistics.median(speeds)
    bench_rate = statistics.median(r[0] for r in rates)
    raw_rate = statistics.median(r[1] for r in rates)
    raw_fast_rate = statistics.median(r[2] for r in rates)
    per_sim_s = statistics.median(frames_per_sim_s)
    bound = max(raw_rate, raw_fast_rate) / per_sim_s
    wire_speed = statistics.median(w[0] for w in wire)
    wire_rate = statistics.median(w[1] for w in wire)
    models_ms = statistics.median(models)
    return [
        BenchRow(
            "lockstep sim speed (triplex, 1 kHz)",
            "sim s / wall s",
            speed,
            1.0,
            "real time",
            f">= {SPEED_TARGET:g}",
            speed >= SPEED_TARGET,
            f"{speed / bound:.0%} of the transport bound below",
        ),
        BenchRow(
            "lockstep CAN frames moved",
            "frames/s",
            finite(bench_rate),
            finite(raw_rate),
            "raw virtual loop, can.Message",
            f">= {FRAME_RATE_TARGET:.0%} of raw",
            bench_rate >= FRAME_RATE_TARGET * raw_rate,
            "bench counts frames_sent + frames_received; raw: same count, "
            f"fan-out {RECEIVERS_PER_FRAME} as in the rig; "
            f"the same raw loop with the bench's CanFrame moves {raw_fast_rate:,.0f} "
            f"(bench {bench_rate / raw_fast_rate:.0%} of that)",
        ),
        BenchRow(
            "lockstep speed the raw virtual bus allows",
            "sim s / wall s",
            finite(bound),
            1.0,
            "real time",
            note=(
                f"fastest raw loop / {per_sim_s:.0f} frames per sim s (3 lanes x 200 Hz x 10 "
                f"AHRS frames, commands): {_bound_note(bound)}"
            ),
        ),
        BenchRow(
            "lockstep speed the wire allows (codecs + virtual)",
            "sim s / wall s",
            finite(wire_speed),
            1.0,
            "real time",
            note=(
                "the scenario's traffic alone, no simulation: AHRS encoded and sent, every "
                "frame checked by each lane's receivers, commands encoded, sent and checked; "
                f"{wire_rate:,.0f} frames/s ({wire_rate / raw_rate:.2f} of the raw "
                f"can.Message loop); {_wire_note(wire_speed)}"
            ),
        ),
        BenchRow(
            "lockstep models alone (no wire)",
            "ms / sim s",
            finite(models_ms),
            note=_models_note(models_ms, wire_speed, wire_rate, raw_rate, speed),
        ),
    ]


def _wire_note(wire_speed: float) -> str:
    """What the wire's own cost leaves of the speed target."""
    if wire_speed < SPEED_TARGET:
        return f"below the {SPEED_TARGET:g}x target whatever the rest costs"
    left_ms = (1.0 / SPEED_TARGET - 1.0 / wire_speed) * 1e3
    return f"at {SPEED_TARGET:g}x it leaves {left_ms:.1f} ms per sim s for the rest"


def _models_note(
    models_ms: float, wire_speed: float, wire_rate: float, raw_rate: float, speed: float
) -> str:
    """The wire and the models together against the frame-rate target's time budget."""
    wire_ms = 1e3 / wire_speed
    frames_per_sim_s = wire_rate / wire_speed
    allowed_ms = 1e3 * frames_per_sim_s / (FRAME_RATE_TARGET * raw_rate)
    rig_rest_ms = 1e3 / speed - wire_ms
    return (
        "one plant, 3 actuators, 3 AHRS models, 3 FCC lanes' laws and monitors at the "
        "scenario's rates; no shadow, manager, logs or telemetry; "
        f"with the wire ({wire_ms:.0f} ms) {wire_ms + models_ms:.0f} ms per sim s, against "
        f"the {allowed_ms:.0f} ms that {FRAME_RATE_TARGET:.0%} of raw allows; the rig spends "
        f"{rig_rest_ms:.0f} ms besides the wire"
    )


def _bound_note(bound: float) -> str:
    """What the bus's own speed leaves of the speed target."""
    if bound <= SPEED_TARGET:
        return (
            f"the {SPEED_TARGET:g}x target needs {SPEED_TARGET / bound:.1f}x the bus "
            "python-can's virtual interface is"
        )
    left_ms = (1.0 / SPEED_TARGET - 1.0 / bound) * 1e3
    return (
        f"at {SPEED_TARGET:g}x the bus leaves {left_ms:.1f} ms per sim s for all the rest "
        "(plants, AHRS, lanes, logs)"
    )
