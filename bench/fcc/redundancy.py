"""The system-level redundancy manager: output monitors, lane states, SAS engagement.

Each step it takes the lane commands, the lanes' sensor-monitor reports, the pilot input and
the measured surface, and returns the surface demand for the PCU through the lane-summing
mechanism (``plant.mechanism``). The SAS is in one of three states:

* ``ENGAGED``: the unfailed lanes drive the mechanism;
* ``PASSIVE``: an unresolvable disagreement, or too few lanes left to compare: the summed SAS
  contribution is frozen for ``passive_hold_s`` at the measured surface minus the pilot
  input, so the surface stays where it was when the failure was confirmed;
* ``MANUAL``: the SAS contribution is removed (faded over ``fade_s``), the pilot flies alone.

Simplex has nothing to compare against: a confirmed failure (silent lane, actuator
disagreement) or the pilot disengages it straight to manual. Duplex and a degraded triplex
need two agreeing lanes; dual-dual needs one intact pair (a pair that disagrees is
disconnected while the other carries on).

Sensor verdicts are taken from the reports of the lanes not failed: a sensor lane is failed
when any of them has isolated it (in lockstep all lanes see the same data and agree).
"""

from __future__ import annotations

from collections.abc import Mapping
from enum import StrEnum

import msgspec

from bench.fcc.architecture import Architecture
from bench.fcc.config import RedundancyConfig
from bench.fcc.events import EventKind, FccEvent
from bench.fcc.lane_state import LaneHealth, LaneStateMachine
from bench.fcc.monitors import Disagreement, Failure, Miscompare, MonitorReport, OutputMonitor
from links.messages import SurfaceCommand
from plant.mechanism import LaneMechanism, MechanismMode
from plant.state import Surfaces


class SasState(StrEnum):
    """Engagement of the stability augmentation as a whole."""

    ENGAGED = "engaged"
    PASSIVE = "passive"
    MANUAL = "manual"


class ManagerOutput(msgspec.Struct, frozen=True):
    """One manager step: the PCU demand, this step's events and the state after it."""

    demand: Surfaces
    events: tuple[FccEvent, ...]
    health: Mapping[str, LaneHealth]
    sas: SasState
    sas_contribution: Surfaces


class RedundancyManager:
    """Runs the output monitors and the lane state machine and drives the mechanism.

    ``authority`` is the optional stroke of the series actuators passed to the mechanism.
    ``collective``: the aircraft has a collective channel, voted, monitored and summed like
    the surfaces. ``history`` keeps every event of the run in order.
    """

    def __init__(
        self,
        config: RedundancyConfig,
        authority: Surfaces | None = None,
        *,
        collective: bool = False,
    ) -> None:
        self.config = config
        self.architecture: Architecture = config.architecture
        self.mechanism = LaneMechanism(
            self.architecture.lane_sum, config.fade_s, authority, collective=collective
        )
        self.lanes = LaneStateMachine(self.architecture.lanes)
        self.output_monitor = OutputMonitor(
            self.architecture.groups, config.output_monitor, collective=collective
        )
        # the unfailed lanes when the output monitor was last told which ones to drop
        self._compared = self.lanes.unfailed()
        self.history: list[FccEvent] = []
        self._sas = SasState.ENGAGED
        self._passive_since: float | None = None
        self._pending: list[FccEvent] = []
        self._started = False

    @property
    def sas(self) -> SasState:
        """The current engagement state."""
        return self._sas

    def disengage(self, t_s: float, reason: str = "pilot disengage") -> None:
        """Pilot (or ground-station) disengage: straight to manual."""
        if self._sas is not SasState.MANUAL:
            self._to_manual(t_s, reason, self._pending)

    def engage(self, t_s: float, reason: str = "pilot engage") -> bool:
        """Re-engage from manual if enough lanes are left; returns whether it engaged."""
        if self._sas is not SasState.MANUAL or not self._enough_lanes():
            return False
        self._sas = SasState.ENGAGED
        self.mechanism.engage()
        self._pending.append(FccEvent(t_s, EventKind.SAS_ENGAGED, "", "", reason))
        return True

    def step(
        self,
        t_s: float,
        dt_s: float,
        pilot: Surfaces,
        commands: Mapping[str, SurfaceCommand | None],
        actuator: Surfaces,
        reports: Mapping[str, MonitorReport] | None = None,
    ) -> ManagerOutput:
        """One FCC step (see the module docstring). Lanes absent from ``commands`` sent
        nothing; ``reports`` are the lanes' sensor-monitor reports (``LaneOutput.report``)."""
        events = self._pending
        self._pending = []
        if not self._started:
            self._started = True
            events.insert(0, FccEvent(t_s, EventKind.SAS_ENGAGED, "", "", "start"))
        if (
            self._sas is SasState.ENGAGED
            and self._monitor(t_s, commands, reports or {}, events) is SasState.PASSIVE
        ):
            self.mechanism.freeze(at=_minus(actuator, pilot))
        unfailed = self.lanes.unfailed()
        lane_demands = {
            lane: command.surfaces
            for lane in unfailed
            if (command := commands.get(lane)) is not None
        }
        if self._sas is SasState.PASSIVE:
            assert self._passive_since is not None
            if t_s - self._passive_since >= self.config.passive_hold_s - 1e-12:
                self._to_manual(t_s, "passive failure: reversion to manual", events)
        demand = self.mechanism.demand(pilot, lane_demands, dt_s)
        if self._sas is SasState.ENGAGED:
            disagreement = self.output_monitor.check_actuator(demand, actuator, dt_s)
            if disagreement is not None:
                self._on_disagreement(t_s, disagreement, events, whole_system=True)
                self.mechanism.freeze(at=_minus(actuator, pilot))
        self.history.extend(events)
        return ManagerOutput(
            demand,
            tuple(events),
            self.lanes.snapshot(),
            self._sas,
            self.mechanism.sas_contribution,
        )

    def _monitor(
        self,
        t_s: float,
        commands: Mapping[str, SurfaceCommand | None],
        reports: Mapping[str, MonitorReport],
        events: list[FccEvent],
    ) -> SasState:
        """Run every monitor and the state machine; returns the SAS state after them."""
        suspects: list[Miscompare] = []
        failures: list[Failure] = []
        disagreements: list[Disagreement] = []
        unfailed = self.lanes.unfailed()
        for lane, report in reports.items():
            if lane not in unfailed:
                continue
            suspects.extend(report.suspects)
            failures.extend(report.failures)
            # a lane already failed here needs no failure (the state machine would ignore it)
            failures.extend(
                Failure(name, "", "isolated by a lane monitor")
                for name in report.failed
                if name in unfailed
            )
            disagreements.extend(report.disagreements)
        if unfailed != self._compared:
            self._compared = unfailed
            self.output_monitor.exclude(
                lane for lane in self.architecture.lanes if lane not in unfailed
            )
        output = self.output_monitor.update(
            {
                lane: None if (command := commands.get(lane)) is None else command.surfaces
                for lane in unfailed
            }
        )
        suspects.extend(output.suspects)
        failures.extend(output.failures)
        disagreements.extend(output.disagreements)
        events.extend(self.lanes.update(t_s, suspects, _first_per_lane(failures)))
        for disagreement in disagreements:
            if self._sas is SasState.ENGAGED:
                self._on_disagreement(t_s, disagreement, events, whole_system=False)
        if self._sas is SasState.ENGAGED and not self._enough_lanes():
            if self.architecture is Architecture.SIMPLEX:
                self._to_manual(t_s, "simplex lane failed", events)
            else:
                self._to_passive(t_s, "too few healthy lanes left to compare", "", events)
        return self._sas

    def _on_disagreement(
        self, t_s: float, disagreement: Disagreement, events: list[FccEvent], whole_system: bool
    ) -> None:
        if self.architecture is Architecture.SIMPLEX:
            self._to_manual(t_s, disagreement.reason, events)
            return
        pair = disagreement.lanes
        if self.architecture is Architecture.DUAL_DUAL and not whole_system and pair:
            others = [
                group
                for group in self.architecture.groups
                if set(group) != set(self.architecture.group_of(pair[0]))
                and all(self.lanes.health[lane] is not LaneHealth.FAILED for lane in group)
            ]
            if others:
                failures = [
                    Failure(lane, disagreement.signal, f"pair disconnected: {disagreement.reason}")
                    for lane in self.architecture.group_of(pair[0])
                ]
                events.extend(self.lanes.update(t_s, (), failures))
                return
        self._to_passive(t_s, disagreement.reason, disagreement.signal, events)

    def _enough_lanes(self) -> bool:
        unfailed = self.lanes.unfailed()
        if self.architecture is Architecture.SIMPLEX:
            return bool(unfailed)
        if self.architecture is Architecture.DUAL_DUAL:
            return any(set(group) <= set(unfailed) for group in self.architecture.groups)
        return len(unfailed) >= 2

    def _to_passive(self, t_s: float, reason: str, signal: str, events: list[FccEvent]) -> None:
        self._sas = SasState.PASSIVE
        self._passive_since = t_s
        events.append(FccEvent(t_s, EventKind.PASSIVE_FAILURE, "", signal, reason))

    def _to_manual(self, t_s: float, reason: str, events: list[FccEvent]) -> None:
        self._sas = SasState.MANUAL
        self._passive_since = None
        if self.mechanism.mode is not MechanismMode.MANUAL:
            self.mechanism.revert()
        events.append(FccEvent(t_s, EventKind.REVERSION_MANUAL, "", "", reason))
        events.append(FccEvent(t_s, EventKind.SAS_DISENGAGED, "", "", reason))


def _minus(a: Surfaces, b: Surfaces) -> Surfaces:
    return Surfaces(
        a.eta_rad - b.eta_rad,
        a.xi_rad - b.xi_rad,
        a.zeta_rad - b.zeta_rad,
        a.collective_rad - b.collective_rad,
    )


def _first_per_lane(failures: list[Failure]) -> list[Failure]:
    seen: dict[str, Failure] = {}
    for failure in failures:
        seen.setdefault(failure.lane, failure)
    return list(seen.values())
