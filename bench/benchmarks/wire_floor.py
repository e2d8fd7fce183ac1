"""The default scenario's CAN traffic with the bench's codecs and nothing else.

Per FCC frame (200 per simulated second) the three AHRS samples are encoded and sent on
their lanes' buses (the scenario's interface, the in-process one by default), the FCC side
drains the three buses, each of the three
lanes checks every frame in its own receivers (as the rig's inline lanes do: a lane
decodes the whole of its group), each lane encodes and sends its surface command, and the
bench reads the nine command frames back into its receivers. No plant, no AHRS model, no
control law, no log: the speed this loop reaches is the most any bench can reach that
moves this traffic through these codecs and this transport, so a target above it cannot be
met by work on the rest.
"""

from __future__ import annotations

import time

import numpy as np

from bench.benchmarks.rig_runs import DEFAULT_SCENARIO
from bench.benchmarks.synthetic import synthetic_sample
from bench.run_description import describe
from bench.scenario.loader import load_scenario
from links.can.bus import open_bus, pending_frames
from links.can.canaerospace import LaneEncoder
from links.can.integrity import LaneReceiver
from links.messages import SurfaceCommand
from plant.state import Surfaces


def wire_only_speed(sim_s: float) -> tuple[float, float]:
    """Simulated seconds per wall second and frames/s (bench-counted) of the wire alone.

    Frames are counted as the rig counts them: those the bench sends (AHRS) plus those it
    receives (commands), so the rate compares with the rig's frame rate row.
    """
    description = describe(load_scenario(DEFAULT_SCENARIO))
    id_map = description.id_map
    lanes = description.lanes  # every lane reads every sensor lane
    fcc_hz = description.rates.fcc_hz  # = the AHRS rate: one sample per lane per FCC frame
    frames_per_run = round(sim_s * fcc_hz)
    rng = np.random.default_rng(3)
    samples = [
        {lane: synthetic_sample(lane, seq, rng) for lane in lanes} for seq in range(frames_per_run)
    ]
    bench_buses = {lane: open_bus(description.buses[lane]) for lane in lanes}
    fcc_buses = {lane: open_bus(description.buses[lane]) for lane in lanes}
    ahrs_encoders = {lane: LaneEncoder(id_map, lane) for lane in lanes}
    command_encoders = {lane: LaneEncoder(id_map, lane) for lane in lanes}
    lane_receivers = {
        fcc: {sensor: LaneReceiver(id_map, sensor) for sensor in lanes} for fcc in lanes
    }
    bench_receivers = {lane: LaneReceiver(id_map, lane) for lane in lanes}
    surfaces = Surfaces(0.01, 0.0, 0.0)
    sent = dict.fromkeys(lanes, 0)
    answered = dict.fromkeys(lanes, 0)
    counted = 0
    try:
        start = time.perf_counter()
        for seq, frame_samples in enumerate(samples):
            now = seq / fcc_hz
            for lane, bus in bench_buses.items():
                for frame in ahrs_encoders[lane].encode_ahrs(frame_samples[lane], now):
                    bus.send(frame)
                    sent[lane] += 1
                    counted += 1
            pending = {lane: pending_frames(bus) for lane, bus in fcc_buses.items()}
            for fcc in lanes:
                for sensor, receiver in lane_receivers[fcc].items():
                    receiver.feed_batch(pending[sensor], now)
                command = SurfaceCommand(fcc, seq, now, surfaces)
                for frame in command_encoders[fcc].encode_command(command, now):
                    fcc_buses[fcc].send(frame)
                    answered[fcc] += 1
            for lane, bus in bench_buses.items():
                commands = pending_frames(bus)
                bench_receivers[lane].feed_batch(commands, now)
                counted += len(commands)
        wall = time.perf_counter() - start
    finally:
        for bus in [*bench_buses.values(), *fcc_buses.values()]:
            bus.shutdown()
    for fcc, receivers in lane_receivers.items():
        for sensor, receiver in receivers.items():
            _check_accepted(f"lane {fcc}, AHRS {sensor}", receiver, sent[sensor])
    for lane, receiver in bench_receivers.items():
        _check_accepted(f"bench, commands of lane {lane}", receiver, answered[lane])
    return sim_s / wall, counted / wall


def _check_accepted(where: str, receiver: LaneReceiver, expected: int) -> None:
    """The receiver accepted every frame sent to it: the loop measured real decoding."""
    if receiver.accepted != expected:
        raise RuntimeError(f"wire floor, {where}: {receiver.accepted} of {expected} accepted")
