"""The bench rig of one run: its parts wired as the run description says, stepped per cycle.

The parts, each with one job:

* :class:`~bench.runner.airframe.Airframe`: the plant behind its PCUs;
* :class:`~bench.runner.bench_buses.BenchBuses`: the bench's side of the lane buses;
* :class:`~bench.runner.ahrs_transmitter.AhrsTransmitter`: the AHRS models and their frames;
* the FCC lanes (:class:`~bench.lanes.lane_sets.LaneSet`: inline, processes or external);
* :class:`~bench.runner.command_receiver.CommandReceiver`: the commands read back, checked;
* the redundancy manager and the transient meter;
* :class:`~bench.runner.frame_schedule.FrameSchedule`: which cycle does what.

``BenchRig.cycle(k)`` is one plant step and everything due in it, in this order:

1. the PCUs follow the current demand and the plant steps (truth at ``t = (k+1) dt``);
2. at phase 0 of the FCC frame, the AHRS lanes sample the truth and their frames go out;
3. at phase ``1 + i``, FCC lane ``i`` reads its buses, votes, runs the laws and sends;
4. at the last phase, the bench reads the commands back, the redundancy manager monitors
   them and drives the lane-summing mechanism, whose output is the next demand.
   An inline lane's commands are read from its bus right after its step (stamped there),
   every bus's at the manager's phase; those of lanes that are not in the bench process in
   every cycle, as they come.

The same code runs in lockstep (``SimClock``) and real time (``WallClock``): only the clock
differs, so a lockstep run is the real-time run without the waiting.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import msgspec

from bench.clock import Clock
from bench.fcc.events import FccEvent
from bench.fcc.lane import LaneOutput
from bench.fcc.redundancy import RedundancyManager, SasState
from bench.fcc.transients import TransientMeter, TransientRecord, TransientReference
from bench.lanes.factory import LaneSetContext, build_lane_set
from bench.lanes.inline_lane import InlineFccLane
from bench.lanes.lane_sets import LaneSet
from bench.run_description import RunDescription
from bench.runner.ahrs_transmitter import AhrsTransmitter
from bench.runner.airframe import Airframe
from bench.runner.bench_buses import BenchBuses, FrameSink
from bench.runner.command_receiver import CommandReceiver
from bench.runner.frame_schedule import FrameSchedule
from bench.scenario.faults import FaultKind
from bench.scenario.model import LaneHosting
from bench.scenario.pilot_inputs import pilot_surfaces
from links.can.bus import open_bus
from links.can.latency import LatencyTracker
from links.messages import SurfaceCommand
from plant.state import AhrsSample, AircraftState, Surfaces


class CycleResult(msgspec.Struct):
    """What one cycle produced that the runner records or publishes."""

    t_s: float
    events: list[FccEvent] = msgspec.field(default_factory=list)
    transients: list[TransientRecord] = msgspec.field(default_factory=list)


class BenchRig:
    """Every part of one in-process run, wired as the run description says."""

    def __init__(
        self,
        description: RunDescription,
        clock: Clock,
        *,
        frame_sink: FrameSink | None = None,
        lane_log_dir: Path | None = None,
        transient_reference: TransientReference | None = None,
    ) -> None:
        self.description = description
        self.scenario = scenario = description.scenario
        self.clock = clock
        self.lanes = description.lanes
        self.schedule = schedule = FrameSchedule.of(scenario.rates, self.lanes)
        self.airframe = Airframe(description.aircraft, schedule.dt_s)
        self.demand = Surfaces()
        self.pilot = Surfaces()
        self._qbar_pa = description.qbar_pa  # worked out once, read at every lane step
        self.fault_times = {  # a late-starting lane is silent from the start
            fault.lane: 0.0 if fault.kind is FaultKind.LANE_LATE_START else fault.t_s
            for fault in reversed(scenario.faults)
        }
        self.latency = LatencyTracker()
        self._t_s = 0.0  # the last manager cycle's time (read by the HIL start-up already)
        self.buses = BenchBuses(description.buses, frame_sink)
        try:
            self.ahrs = AhrsTransmitter(
                scenario,
                self.lanes,
                description.id_map,
                self.buses,
                self.latency,
                description.seed,
            )
            self.commands = CommandReceiver(
                self.lanes, description.id_map, self.buses, self.latency, clock
            )
            self._fcc: LaneSet = build_lane_set(
                LaneSetContext(
                    scenario=scenario,
                    hosting=description.hosting,
                    fcc_config=description.fcc,
                    id_map=description.id_map,
                    aircraft=description.aircraft,
                    fcc_dt_s=schedule.fcc_dt_s,
                    open_fcc_bus=lambda sensor_lane: open_bus(description.buses[sensor_lane]),
                    send=lambda lane, frame: self.buses.send(lane, (frame,)),
                    latency=self.latency,
                    step_source=self._hil_step,
                    endpoint=description.lane_endpoint,
                    run=scenario.name,
                    log_dir=lane_log_dir,
                )
            )
        except BaseException:
            self.buses.close()
            raise
        self.fcc_lanes: dict[str, InlineFccLane] = dict(self._fcc.inline)
        authority = Surfaces(*description.fcc.laws.series_authority())
        self.manager = RedundancyManager(
            description.fcc.redundancy,
            authority,
            collective=description.aircraft.has_collective,
        )
        self.transient_meter = TransientMeter(
            description.fcc.transients, reference=transient_reference
        )
        self.lane_outputs: dict[str, LaneOutput | None] = dict.fromkeys(self.lanes)
        self.applied: dict[str, SurfaceCommand | None] = dict.fromkeys(self.lanes)
        # lanes elsewhere (processes, an external FCC) answer whenever they are done: read
        # their buses every cycle, so a command is stamped within a cycle of its arrival
        self.waits_on_commands = description.hosting is not LaneHosting.INLINE
        """Whether :meth:`receive_commands_until` is worth calling between cycles."""

    def cycle(self, k: int) -> CycleResult:
        """Plant step ``k`` and every task due in it (see the module docstring)."""
        schedule = self.schedule
        t_s = (k + 1) * schedule.dt_s
        self.airframe.step(self.demand)
        result = CycleResult(t_s)
        manager_due = schedule.manager_due(k)
        meter = self.transient_meter
        # the state is derived only when read: by an open transient window, by the manager's
        # cycle (whose state is the baseline of any event in it), by the AHRS, by the recorders
        if meter.watching or manager_due:
            result.transients = meter.observe(self.airframe.state)
        self.pilot = pilot_surfaces(self.scenario.inputs, t_s)
        now = self.clock.now()
        if schedule.ahrs_due(k):
            self.ahrs.transmit(self.airframe.state, now)
        lanes_due = schedule.lanes_due(k)
        for lane in lanes_due:
            self.lane_outputs[lane] = self._fcc.step_lane(lane, now, self.pilot, self._qbar_pa)
        if manager_due or self.waits_on_commands:
            self.commands.receive()
        elif lanes_due:  # inline lanes answer on their own buses at once: read just those
            self.commands.receive(lanes_due)
        if manager_due:
            self._fcc.apply_faults(t_s)
            self._run_manager(t_s, now, result)
        return result

    def _run_manager(self, t_s: float, now: float, result: CycleResult) -> None:
        self._t_s = t_s
        self._fcc.exchange(now, self.pilot)
        commands = self.commands.latest(now)
        applied_at = self.clock.now()  # the manager takes these commands now
        for lane, command in commands.items():
            if command is not None:
                self.latency.note_command_applied(lane, command.source_seq, applied_at)
        direct = self._fcc.commands(now)  # an FCC that answers off the buses (MAVLink HIL)
        if direct is not None:
            commands.update(direct)
        self.applied = commands
        reports = self._fcc.reports(self.lane_outputs)
        managed = self.manager.step(
            t_s, self.schedule.fcc_dt_s, self.pilot, commands, self.surfaces, reports
        )
        self.demand = managed.demand
        for event in managed.events:
            self.transient_meter.on_event(event)
        result.events.extend(managed.events)

    def _hil_step(self) -> tuple[list[AhrsSample], AircraftState, float]:
        """This FCC step's AHRS samples, truth and time, for the MAVLink HIL endpoint."""
        samples = [sample for sample in self.ahrs.samples.values() if sample is not None]
        return samples, self.state, self._t_s

    @property
    def state(self) -> AircraftState:
        """The plant's state after the last cycle (the truth)."""
        return self.airframe.state

    @property
    def surfaces(self) -> Surfaces:
        """The surface positions (actuator outputs), rad."""
        return self.airframe.surfaces

    @property
    def sas_state(self) -> SasState:
        """The SAS engagement as the redundancy manager holds it."""
        return self.manager.sas

    def prefetch_lane_frames(self, keep_going: Callable[[], bool]) -> None:
        """Let the FCC side read the frames waiting on its buses now, while ``keep_going()``
        (in a cycle's slack), rather than at the next lane step; nothing else changes."""
        self._fcc.prefetch(keep_going)

    def receive_commands_until(self, until_s: float) -> None:
        """Wait on the lane buses for commands until ``until_s`` (see ``CommandReceiver``)."""
        self.commands.receive_until(until_s)

    def set_parameter(self, name: str, value: float) -> None:
        """Set one SAS parameter wherever the lanes compute; ``FccConfigError`` if refused."""
        self._fcc.set_parameter(name, value)

    def voted_rates(self) -> dict[str, float | None]:
        """``p``, ``q``, ``r`` (rad/s) as the first lane that has voted them voted, wherever it
        computes (empty when no lane has, or an external FCC does not say)."""
        return self._fcc.voted(self.lane_outputs)

    def lane_alive(self, lane: str) -> bool:
        """Whether ``lane``'s FCC is computing (not killed, not stopped) as far as we know."""
        return self._fcc.alive(lane)

    def lane_loads(self) -> dict[str, float]:
        """Lane processes' p99 step time over their period (empty for lanes inline)."""
        return self._fcc.step_loads()

    def lane_summary(self) -> dict[str, Any]:
        """Where the lanes ran, their final health and, for processes, pids and exit codes."""
        summary: dict[str, Any] = {
            "hosting": self.description.hosting.value,
            "health": {lane: h.value for lane, h in self.manager.lanes.health.items()},
        }
        summary.update(self._fcc.summary())
        return summary

    def can_summary(self) -> dict[str, Any]:
        """Frames sent (garbage included, and counted apart) and received by the bench, and
        its receivers' reject counters."""
        return {
            "frames_sent": self.buses.frames_sent,
            "garbage_frames_sent": self.ahrs.garbage_sent,
            "undecodable_samples": self.buses.undecodable(),
            "frames_received": self.commands.frames_received,
            "rejects": self.commands.counters(),
        }

    def stop_lanes(self) -> None:
        """Stop the FCC lanes (processes exit and are reaped); closing later is harmless."""
        self._fcc.close()

    def close(self) -> None:
        """Shut the lanes and every bus down; closing twice is harmless."""
        self._fcc.close()
        self.buses.close()
