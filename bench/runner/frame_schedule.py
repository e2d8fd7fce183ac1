"""The FCC frame: which plant cycle does what, worked out once for the rig and the run loop.

An FCC frame is ``fcc_every`` plant cycles. Its phase 0 samples and sends the AHRS (when an
AHRS sample is due), lane ``i`` computes at phase ``1 + i`` (staggered: each 1 ms real-time
cycle stays short, and lanes of a real rig are not in step either), and the last phase reads
the commands back and runs the redundancy manager. With the FCC at the plant rate everything
runs in the one cycle.
"""

from __future__ import annotations

import msgspec

from bench.scenario.model import Rates


class FrameSchedule(msgspec.Struct, frozen=True):
    """Plant-cycle arithmetic of one run's rates and lanes."""

    dt_s: float
    fcc_dt_s: float
    ahrs_every: int
    fcc_every: int
    manager_phase: int
    lanes_in_phase: tuple[tuple[str, ...], ...]

    @classmethod
    def of(cls, rates: Rates, lanes: tuple[str, ...]) -> FrameSchedule:
        """The schedule of ``lanes`` at ``rates`` (each rate divides the plant rate)."""
        every = round(rates.plant_hz / rates.fcc_hz)
        phases: list[list[str]] = [[] for _ in range(every)]
        for index, lane in enumerate(lanes):
            phases[1 + index % (every - 1) if every > 1 else 0].append(lane)
        return cls(
            dt_s=1.0 / rates.plant_hz,
            fcc_dt_s=1.0 / rates.fcc_hz,
            ahrs_every=round(rates.plant_hz / rates.ahrs_hz),
            fcc_every=every,
            manager_phase=every - 1 if every > 1 else 0,
            lanes_in_phase=tuple(tuple(lanes_due) for lanes_due in phases),
        )

    def ahrs_due(self, cycle: int) -> bool:
        """Whether plant cycle ``cycle`` samples and sends the AHRS."""
        return cycle % self.ahrs_every == 0

    def lanes_due(self, cycle: int) -> tuple[str, ...]:
        """The inline FCC lanes that compute in plant cycle ``cycle``."""
        return self.lanes_in_phase[cycle % self.fcc_every]

    def manager_due(self, cycle: int) -> bool:
        """Whether plant cycle ``cycle`` reads the commands and runs the redundancy manager."""
        return cycle % self.fcc_every == self.manager_phase

    def quiet_cycle(self, period: int, record_every: int) -> int:
        """The cycle within ``period`` for a side task (telemetry): the last manager cycle
        (the lightest of the FCC frame) that records no row, else the period's last cycle."""
        for k in range(period - 1, -1, -1):
            if self.manager_due(k) and k % record_every != record_every - 1:
                return k
        return period - 1
