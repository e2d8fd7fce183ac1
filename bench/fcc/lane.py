"""One FCC lane: votes the AHRS samples it sees, monitors them, runs the SAS laws.

This is the per-lane object the runner drives, in the bench process or in a lane process.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import msgspec

from bench.fcc.architecture import Architecture
from bench.fcc.config import FccConfig
from bench.fcc.laws import ControlLaws, LawsOutput
from bench.fcc.monitors import MonitorReport, SensorMonitor
from bench.fcc.voting import VoteResult, voted_value
from links.messages import SurfaceCommand
from plant.state import AhrsSample, Surfaces

if TYPE_CHECKING:
    from bench.fcc.heli_sas import HelicopterSas


class LaneOutput(msgspec.Struct, frozen=True):
    """One lane step: its command (``None`` when it had no usable rate), votes and verdicts."""

    lane: str
    command: SurfaceCommand | None
    votes: Mapping[str, VoteResult]
    report: MonitorReport
    laws: LawsOutput | None


class FccLane:
    """FCC lane ``name`` of ``architecture``, stepped every ``dt_s`` (the FCC period).

    It sees the AHRS samples of its own group (``Architecture.group_of``): all three in a
    triplex, both in a duplex, its pair's in a dual-dual. ``laws`` exposes ``set_gain``.
    """

    def __init__(self, name: str, config: FccConfig, dt_s: float) -> None:
        architecture: Architecture = config.redundancy.architecture
        self.name = name
        self.group = architecture.group_of(name)
        self.laws = ControlLaws(config.laws, dt_s)
        self.helicopter: HelicopterSas | None = None
        if config.laws.helicopter is not None:
            from bench.fcc.heli_sas import HelicopterSas

            self.helicopter = HelicopterSas(config.laws.helicopter, dt_s)
        self._last_attitude = (0.0, 0.0, 0.0)
        # the collective law flies on nz: it is voted and cross-monitored like the rates
        heli = config.laws.helicopter
        self._watch_nz = heli is not None and heli.collective is not None
        self._last_nz = 1.0
        self.monitor = SensorMonitor(self.group, config.redundancy.monitor, nz=self._watch_nz)
        self._last_own_seq = -1

    def step(
        self,
        samples: Mapping[str, AhrsSample | None],
        pilot: Surfaces,
        qbar_pa: float,
        t_s: float,
    ) -> LaneOutput:
        """One FCC step.

        ``samples`` holds the newest sample of each sensor lane it sees (``None``, or absent,
        when none arrived this step; lanes outside its group are ignored). The command's
        ``source_seq`` is the seq of this lane's own sample, or the last one seen.
        """
        own = samples.get(self.name)
        if own is not None:
            self._last_own_seq = own.seq
        # the SENSOR_SIGNALS (p, q, r) of each sample, read once per sample
        p_values: dict[str, float | None] = {}
        q_values: dict[str, float | None] = {}
        r_values: dict[str, float | None] = {}
        for lane in self.group:
            sample = samples.get(lane)
            if sample is None:
                p_values[lane] = q_values[lane] = r_values[lane] = None
            else:
                p_values[lane], q_values[lane], r_values[lane] = sample.p, sample.q, sample.r
        values = {"p": p_values, "q": q_values, "r": r_values}
        if self._watch_nz:
            values["nz"] = {
                lane: None if (sample := samples.get(lane)) is None else sample.nz_g
                for lane in self.group
            }
        votes, report = self.monitor.update(values)
        p, q, r = votes["p"].voted, votes["q"].voted, votes["r"].voted
        if p is None or q is None or r is None:
            return LaneOutput(self.name, None, votes, report, None)
        if self.helicopter is None:
            laws = self.laws.update(p, q, r, pilot, qbar_pa)
        else:
            healthy = tuple(lane for lane in self.group if lane not in report.failed)
            attitude = _voted_attitude(healthy, samples) or self._last_attitude
            self._last_attitude = attitude
            if self._watch_nz:
                nz = votes["nz"].voted
                self._last_nz = self._last_nz if nz is None else nz
            laws = self.helicopter.update((p, q, r), *attitude, pilot, self._last_nz)
        command = SurfaceCommand(self.name, self._last_own_seq, t_s, laws.surfaces)
        return LaneOutput(self.name, command, votes, report, laws)


def _voted_attitude(
    group: tuple[str, ...], samples: Mapping[str, AhrsSample | None]
) -> tuple[float, float, float] | None:
    """``theta, phi, a_y`` of the samples of ``group`` (the lanes' sensors not isolated), voted
    as the rates are (mid-value of three, average of two); None when none came this step."""
    present = [s for lane in group if (s := samples.get(lane)) is not None]
    if not present:
        return None
    return (
        voted_value([s.theta for s in present]),
        voted_value([s.phi for s in present]),
        voted_value([s.ay for s in present]),
    )
