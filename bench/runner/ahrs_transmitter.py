"""The AHRS side of the bench: one sensor model per lane sampling the truth, its frames out on
that lane's bus, and the garbage frames a ``garbage_frames`` fault injects there."""

from __future__ import annotations

import math
import random
from collections.abc import Sequence

import can
from msgspec.structs import replace

from bench.runner.bench_buses import BenchBuses
from bench.scenario.faults import SENSOR_FAULT_KINDS, FaultKind, ScheduledFault
from bench.scenario.model import Scenario
from links.can.canaerospace import LaneEncoder
from links.can.idmap import IdMap
from links.can.latency import LatencyTracker
from plant.ahrs import AhrsLane, SensorFault
from plant.state import AhrsSample, AircraftState


class AhrsTransmitter:
    """Samples every lane's AHRS model and sends its CANaerospace frames, stamped and traced
    for the latency measurement; the scenario's sensor faults are injected in the models."""

    def __init__(
        self,
        scenario: Scenario,
        lanes: Sequence[str],
        id_map: IdMap,
        buses: BenchBuses,
        latency: LatencyTracker,
        seed: int,
    ) -> None:
        config = replace(scenario.ahrs, sample_rate_hz=scenario.rates.ahrs_hz)
        self.models = {
            lane: AhrsLane(lane, config, seed=seed * 100 + index)
            for index, lane in enumerate(lanes)
        }
        for fault in scenario.faults:
            if fault.kind in SENSOR_FAULT_KINDS:
                self.models[fault.lane].inject(
                    SensorFault(
                        str(fault.kind), fault.signal, fault.magnitude, fault.t_s, fault.duration_s
                    )
                )
        self._garbage: list[ScheduledFault] = [
            fault for fault in scenario.faults if fault.kind is FaultKind.GARBAGE_FRAMES
        ]
        self._garbage_counts = [0] * len(self._garbage)
        """Frames sent so far for each garbage fault that gives a rate."""
        self._encoders = {lane: LaneEncoder(id_map, lane) for lane in lanes}
        self._buses = buses
        self._latency = latency
        self._rng = random.Random(seed)
        self.samples: dict[str, AhrsSample | None] = dict.fromkeys(lanes)
        self.garbage_sent = 0

    def transmit(self, state: AircraftState, now: float) -> None:
        """Sample ``state`` on every lane and send each sample's frames at bench time ``now``
        (a lane whose model has no sample this time sends none), then any garbage due."""
        buses, latency = self._buses, self._latency
        for lane, model in self.models.items():
            sample = model.sample(state)
            self.samples[lane] = sample
            if sample is not None:
                latency.note_sample_sent(lane, sample.seq, now)
                buses.send(lane, self._encoders[lane].encode_ahrs(sample, now))
            due = self._garbage_due(lane, state.t_s)
            if due:
                buses.send(lane, tuple(self._garbage_frame(now) for _ in range(due)))
                self.garbage_sent += due

    def _garbage_due(self, lane: str, t_s: float) -> int:
        """How many garbage frames ``lane``'s faults owe at ``t_s``: ``magnitude`` frames per
        second since each fault began (one per AHRS sample when it gives no rate)."""
        due = 0
        for index, fault in enumerate(self._garbage):
            if fault.lane != lane:
                continue
            end = math.inf if fault.duration_s is None else fault.t_s + fault.duration_s
            if not fault.t_s <= t_s < end:
                continue
            if fault.magnitude <= 0.0:
                due += 1
                continue
            owed = math.floor((t_s - fault.t_s) * fault.magnitude + 1e-9) + 1
            due += owed - self._garbage_counts[index]
            self._garbage_counts[index] = owed
        return due

    def _garbage_frame(self, now: float) -> can.Message:
        """A frame of random ID, length and bytes (the receivers must reject and count it)."""
        rng = self._rng
        dlc = rng.randint(0, 8)
        return can.Message(
            timestamp=now,
            arbitration_id=rng.randint(0, 0x7FF),
            is_extended_id=False,
            data=bytes(rng.getrandbits(8) for _ in range(dlc)),
        )
