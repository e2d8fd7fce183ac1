"""One FCC lane: votes the AHRS samples it sees, monitors them, runs the SAS laws.

This is the per-lane object the runner drives, in the bench process or in a lane process.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from operator import attrgetter

from bench.fcc.architecture import Architecture
from bench.fcc.config import SENSOR_SIGNALS, FccConfig
from bench.fcc.laws import ControlLaws, LawsOutput
from bench.fcc.monitors import MonitorReport, SensorMonitor
from bench.fcc.voting import VoteResult
from links.messages import SurfaceCommand
from plant.state import AhrsSample, Surfaces

_READ_SIGNAL = tuple((signal, attrgetter(signal)) for signal in SENSOR_SIGNALS)
"""Each voted signal with the getter of its value from an ``AhrsSample``."""


@dataclass(frozen=True, slots=True)
class LaneOutput:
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
        self.monitor = SensorMonitor(self.group, config.redundancy.monitor)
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
        offered = [(lane, samples.get(lane)) for lane in self.group]
        values = {
            signal: {lane: None if sample is None else read(sample) for lane, sample in offered}
            for signal, read in _READ_SIGNAL
        }
        votes, report = self.monitor.update(values)
        p, q, r = (votes[signal].voted for signal in SENSOR_SIGNALS)
        if p is None or q is None or r is None:
            return LaneOutput(self.name, None, votes, report, None)
        laws = self.laws.update(p, q, r, pilot, qbar_pa)
        command = SurfaceCommand(self.name, self._last_own_seq, t_s, laws.surfaces)
        return LaneOutput(self.name, command, votes, report, laws)
