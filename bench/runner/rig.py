"""The bench rig of one run: plant, actuators, AHRS lanes, CAN buses, FCC lanes, monitors.

``BenchRig.cycle(k)`` is one plant step and everything due in it, in a fixed order:

1. the actuators follow the current demand and the plant steps (truth at ``t = (k+1) dt``);
2. at phase 0 of the FCC frame, the AHRS lanes sample the truth and the bench sends their
   frames on each lane's bus;
3. at phase ``1 + i``, FCC lane ``i`` reads its buses, votes, runs the laws and sends its
   commands (the lanes are staggered across the frame, as real lanes are not in step);
4. at the last phase, the bench reads the commands back, the redundancy manager monitors them
   and drives the lane-summing mechanism, whose output is the next demand for the actuators.
   Commands of lanes that are not in the bench process are read in every cycle, as they come.

The same code runs in lockstep (``SimClock``) and real time (``WallClock``): only the clock
differs, so a lockstep run is the real-time run without the waiting.
"""

from __future__ import annotations

import itertools
import math
import random
import select
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import can

from bench.clock import Clock
from bench.errors import FccConfigError
from bench.fcc.config import FccConfig
from bench.fcc.events import FccEvent
from bench.fcc.lane import LaneOutput
from bench.fcc.redundancy import ManagerOutput, RedundancyManager, SasState
from bench.fcc.transients import TransientMeter, TransientRecord
from bench.lanes.channels import lane_bus_config
from bench.lanes.factory import LaneSetContext, build_lane_set
from bench.lanes.lane_sets import LaneSet
from bench.runner.inline_lane import InlineFccLane
from bench.scenario.faults import SENSOR_FAULT_KINDS, FaultKind, ScheduledFault
from bench.scenario.model import LaneHosting, Scenario
from bench.scenario.pilot_inputs import pilot_surfaces
from links.can.bus import BusConfig, open_bus
from links.can.canaerospace import LaneEncoder
from links.can.idmap import IdMap
from links.can.integrity import LaneReceiver
from links.can.latency import LatencyTracker
from links.messages import SurfaceCommand
from links.zenoh.session import DEFAULT_ENDPOINT
from plant.actuator import Actuator
from plant.ahrs import AhrsLane, SensorFault
from plant.aircraft import Aircraft
from plant.aircraft_plant import AircraftPlant
from plant.state import AhrsSample, AircraftState, Surfaces

SEA_LEVEL_DENSITY_KG_M3 = 1.225
COMMAND_POLL_S = 0.0002
"""Longest wait on one lane bus in turn, for buses without a file descriptor (zenoh)."""
_AXES = ("eta", "xi", "zeta")
_run_ids = itertools.count()
"""Per-process counter that keeps the virtual CAN channels of concurrent rigs apart."""

FrameSink = Callable[[str, can.Message], None]
"""Receives every frame the bench sends or receives on a lane bus (for the CAN logs)."""


@dataclass(slots=True)
class CycleResult:
    """What one cycle produced that the runner records or publishes."""

    t_s: float
    fcc_ran: bool = False
    events: list[FccEvent] = field(default_factory=list)
    transients: list[TransientRecord] = field(default_factory=list)


def manager_phase(fcc_every: int) -> int:
    """The cycle of an FCC frame of ``fcc_every`` plant cycles in which the bench reads the
    commands and runs the redundancy manager: the last one."""
    return fcc_every - 1 if fcc_every > 1 else 0


class BenchRig:
    """Every part of one in-process run, wired as the scenario says."""

    def __init__(
        self,
        scenario: Scenario,
        aircraft: Aircraft,
        fcc_config: FccConfig,
        id_map: IdMap,
        clock: Clock,
        *,
        seed: int,
        frame_sink: FrameSink | None = None,
        hosting: LaneHosting = LaneHosting.INLINE,
        lane_endpoint: str = DEFAULT_ENDPOINT,
        lane_log_dir: Path | None = None,
    ) -> None:
        self.scenario = scenario
        self.aircraft = aircraft
        self.fcc_config = fcc_config
        self.clock = clock
        rates = scenario.rates
        self.dt_s = 1.0 / rates.plant_hz
        self.ahrs_every = round(rates.plant_hz / rates.ahrs_hz)
        self.fcc_every = round(rates.plant_hz / rates.fcc_hz)
        self.fcc_dt_s = 1.0 / rates.fcc_hz
        self.lanes = fcc_config.redundancy.architecture.lanes
        self._frame_sink = frame_sink
        self._rng = random.Random(seed)

        self.plant = AircraftPlant(aircraft, self.dt_s)
        self.actuators = {
            axis: Actuator(aircraft.actuators[axis]) for axis in ("eta", "xi", "zeta")
        }
        self.demand = Surfaces()
        self.pilot = Surfaces()
        rho = aircraft.trim.rho_kg_m3 or SEA_LEVEL_DENSITY_KG_M3
        self.qbar_pa = 0.5 * rho * aircraft.trim.U0_m_s**2

        ahrs_config = replace(scenario.ahrs, sample_rate_hz=rates.ahrs_hz)
        self.ahrs = {
            lane: AhrsLane(lane, ahrs_config, seed=seed * 100 + index)
            for index, lane in enumerate(self.lanes)
        }
        self._lane_faults: list[ScheduledFault] = []
        for fault in scenario.faults:
            if fault.lane not in self.lanes:
                raise ValueError(f"fault on lane {fault.lane!r}: lanes are {', '.join(self.lanes)}")
            if fault.kind in SENSOR_FAULT_KINDS:
                self.ahrs[fault.lane].inject(
                    SensorFault(
                        str(fault.kind), fault.signal, fault.magnitude, fault.t_s, fault.duration_s
                    )
                )
            else:
                self._lane_faults.append(fault)
        self.fault_times = {  # a late-starting lane is silent from the start
            fault.lane: 0.0 if fault.kind is FaultKind.LANE_LATE_START else fault.t_s
            for fault in reversed(scenario.faults)
        }
        self.hosting = hosting

        run_id = next(_run_ids)
        # lanes meant to be processes but run inline (lockstep) share the in-process bus
        interface = (
            "virtual" if scenario.lanes is not LaneHosting.INLINE else scenario.can.interface
        )
        self._channels = {
            lane: _channel(scenario, id_map, lane, run_id, interface) for lane in self.lanes
        }
        self._bus_configs = {
            lane: BusConfig(
                interface=interface,
                channel=self._channels[lane],
                bitrate=scenario.can.bitrate,
            )
            if hosting is LaneHosting.INLINE
            else lane_bus_config(
                scenario, id_map, lane, zenoh_endpoint=lane_endpoint, cross_process=True
            )
            for lane in self.lanes
        }
        self.frames_sent = 0
        self.frames_received = 0
        self._t_s = 0.0
        self.bench_buses: dict[str, can.BusABC] = {}
        self.fcc_lanes: dict[str, InlineFccLane] = {}
        self._fcc: LaneSet | None = None
        self.latency = LatencyTracker()
        try:
            for lane in self.lanes:
                self.bench_buses[lane] = open_bus(self._bus_configs[lane])
            self._fcc = build_lane_set(
                LaneSetContext(
                    scenario=scenario,
                    hosting=hosting,
                    fcc_config=fcc_config,
                    id_map=id_map,
                    aircraft=aircraft,
                    fcc_dt_s=self.fcc_dt_s,
                    open_fcc_bus=lambda sensor_lane: open_bus(self._bus_configs[sensor_lane]),
                    send=self._send_frame,
                    latency=self.latency,
                    step_source=self._hil_step,
                    endpoint=lane_endpoint,
                    run=scenario.name,
                    log_dir=lane_log_dir,
                )
            )
            self.fcc_lanes = dict(self._fcc.inline)
        except BaseException:
            self.close()
            raise
        self.encoders = {lane: LaneEncoder(id_map, lane) for lane in self.lanes}
        self.receivers = {
            lane: LaneReceiver(id_map, lane, latency=self.latency) for lane in self.lanes
        }
        authority = Surfaces(
            fcc_config.laws.pitch.authority_rad,
            fcc_config.laws.roll.authority_rad,
            fcc_config.laws.yaw.authority_rad,
        )
        self.manager = RedundancyManager(fcc_config.redundancy, authority)
        self.transient_meter = TransientMeter(fcc_config.transients)
        self.samples: dict[str, AhrsSample | None] = dict.fromkeys(self.lanes)
        self.lane_outputs: dict[str, LaneOutput | None] = dict.fromkeys(self.lanes)
        self.commands: dict[str, SurfaceCommand | None] = dict.fromkeys(self.lanes)
        self.last_manager: ManagerOutput | None = None
        # Staggered FCC frame: AHRS out at phase 0, lane i computes at phase 1 + i, the bench
        # reads the commands and runs the redundancy manager at the last phase. Spreading the
        # work keeps every 1 ms real-time cycle short; lanes of a real rig are not in step
        # either. With the FCC at the plant rate everything runs in the one cycle.
        every = self.fcc_every
        self._manager_phase = manager_phase(every)
        self._lanes_in_phase: list[list[str]] = [[] for _ in range(every)]
        for index, lane in enumerate(self.lanes):
            phase = 1 + index % (every - 1) if every > 1 else 0
            self._lanes_in_phase[phase].append(lane)
        # lanes elsewhere (processes, an external FCC) answer whenever they are done: read
        # their buses every cycle, so a command is stamped within a cycle of its arrival
        self._commands_any_time = hosting is not LaneHosting.INLINE
        self._bus_fds: dict[int, str] | None = None
        self._garbage_sent = 0

    @property
    def manager_phase(self) -> int:
        """The cycle of the FCC frame in which the commands are read and managed."""
        return self._manager_phase

    def prefetch_lane_frames(self, keep_going: Callable[[], bool]) -> None:
        """Let the FCC side read the frames waiting on its buses now, while ``keep_going()``
        (in a cycle's slack), rather than at the next lane step; nothing else changes."""
        assert self._fcc is not None
        self._fcc.prefetch(keep_going)

    @property
    def state(self) -> AircraftState:
        """The plant's state after the last cycle (the truth)."""
        return self.plant.state

    @property
    def sas_state(self) -> SasState:
        """The SAS engagement as the redundancy manager holds it."""
        return self.manager.sas

    @property
    def surfaces(self) -> Surfaces:
        """The surface positions (actuator outputs), rad."""
        return Surfaces(
            self.actuators["eta"].position_rad,
            self.actuators["xi"].position_rad,
            self.actuators["zeta"].position_rad,
        )

    def cycle(self, k: int) -> CycleResult:
        """Plant step ``k`` and every task due in it (see the module docstring)."""
        t_s = (k + 1) * self.dt_s
        dt = self.dt_s
        demand = self.demand
        positions = Surfaces(
            self.actuators["eta"].step(demand.eta_rad, dt),
            self.actuators["xi"].step(demand.xi_rad, dt),
            self.actuators["zeta"].step(demand.zeta_rad, dt),
        )
        self.plant.advance(dt, positions)
        result = CycleResult(t_s)
        phase = k % self.fcc_every
        meter = self.transient_meter
        # the state is derived only when read: by an open transient window, by the manager's
        # cycle (whose state is the baseline of any event in it), by the AHRS, by the recorders
        if meter.watching or phase == self._manager_phase:
            result.transients = meter.observe(self.plant.state)
        self.pilot = pilot_surfaces(self.scenario.inputs, t_s)
        now = self.clock.now()
        if k % self.ahrs_every == 0:
            self._send_ahrs(self.plant.state, now)
        lanes_due = self._lanes_in_phase[phase]
        for lane in lanes_due:
            self.lane_outputs[lane] = self._fcc_lanes_step(lane, now)
        if lanes_due or phase == self._manager_phase or self._commands_any_time:
            self._receive_commands()
        if phase == self._manager_phase:
            self._apply_lane_faults(t_s)
            self._run_manager(t_s, now, result)
        return result

    def _fcc_lanes_step(self, lane: str, now: float) -> LaneOutput | None:
        assert self._fcc is not None
        return self._fcc.step_lane(lane, now, self.pilot, self.qbar_pa)

    def _send_frame(self, lane: str, frame: can.Message) -> None:
        """Send one frame on ``lane``'s bench-side bus, counted and logged."""
        self.bench_buses[lane].send(frame)
        self.frames_sent += 1
        if self._frame_sink is not None:
            self._frame_sink(lane, frame)

    def _hil_step(self) -> tuple[list[AhrsSample], AircraftState, float]:
        """This FCC step's AHRS samples, truth and time, for the MAVLink HIL endpoint."""
        samples = [sample for sample in self.samples.values() if sample is not None]
        return samples, self.state, self._t_s

    def _send_ahrs(self, state: AircraftState, now: float) -> None:
        sink = self._frame_sink
        for lane, model in self.ahrs.items():
            sample = model.sample(state)
            self.samples[lane] = sample
            bus = self.bench_buses[lane]
            if sample is not None:
                self.latency.note_sample_sent(lane, sample.seq, now)
                for frame in self.encoders[lane].encode_ahrs(sample, now):
                    bus.send(frame)
                    self.frames_sent += 1
                    if sink is not None:
                        sink(lane, frame)
            if self._garbage_due(lane, state.t_s):
                frame = self._garbage_frame(now)
                bus.send(frame)
                self.frames_sent += 1
                self._garbage_sent += 1
                if sink is not None:
                    sink(lane, frame)

    def _receive_commands(self) -> None:
        """Read the command frames that arrived, stamped on arrival (latency is measured here)."""
        for lane, bus in self.bench_buses.items():
            self._drain_commands(lane, bus)

    def _drain_commands(self, lane: str, bus: can.BusABC) -> None:
        while (message := bus.recv(0.0)) is not None:
            self._take_command(lane, message)

    def _take_command(self, lane: str, message: can.Message) -> None:
        self.receivers[lane].feed(message, self.clock.now())
        self.frames_received += 1
        if self._frame_sink is not None:
            self._frame_sink(lane, message)

    @property
    def waits_on_commands(self) -> bool:
        """Whether :meth:`receive_commands_until` is worth calling between cycles: the lanes
        answer from elsewhere (processes, an external FCC), whenever they are done."""
        return self._commands_any_time

    def receive_commands_until(self, until_s: float) -> None:
        """Block on the lane buses until ``until_s`` (bench clock), feeding command frames as
        they arrive, so their latency is stamped on arrival rather than at the next cycle.

        Buses that have a file descriptor (``udp_multicast``, SocketCAN) are waited on
        together with ``select``; otherwise each is waited on in turn for at most
        ``COMMAND_POLL_S``.
        """
        clock = self.clock
        buses = self.bench_buses
        if self._bus_fds is None:
            self._bus_fds = _file_descriptors(buses)
        fds = self._bus_fds
        while (remaining := until_s - clock.now()) > 0.0:
            if fds:
                readable, _, _ = select.select(list(fds), [], [], remaining)
                for fd in readable:
                    lane = fds[fd]
                    self._drain_commands(lane, buses[lane])
                continue
            for lane, bus in buses.items():
                wait = min(until_s - clock.now(), COMMAND_POLL_S)
                if wait <= 0.0:
                    return
                message = bus.recv(wait)
                if message is not None:
                    self._take_command(lane, message)
                    self._drain_commands(lane, bus)

    def _run_manager(self, t_s: float, now: float, result: CycleResult) -> None:
        result.fcc_ran = True
        assert self._fcc is not None
        self._t_s = t_s
        self._fcc.exchange(now, self.pilot)
        for lane, receiver in self.receivers.items():
            self.commands[lane] = receiver.latest_command(now)
        applied_at = self.clock.now()  # the manager takes these commands now
        for lane, command in self.commands.items():
            if command is not None:
                self.latency.note_command_applied(lane, command.source_seq, applied_at)
        direct = self._fcc.commands(now)  # an FCC that answers off the buses (MAVLink HIL)
        if direct is not None:
            self.commands.update(direct)
        reports = self._fcc.reports(self.lane_outputs)
        managed = self.manager.step(
            t_s, self.fcc_dt_s, self.pilot, self.commands, self.surfaces, reports
        )
        self.last_manager = managed
        self.demand = managed.demand
        for event in managed.events:
            self.transient_meter.on_event(event)
        result.events.extend(managed.events)

    def _apply_lane_faults(self, t_s: float) -> None:
        assert self._fcc is not None
        self._fcc.apply_faults(t_s)

    def set_parameter(self, name: str, value: float) -> None:
        """Set one SAS parameter wherever the lanes compute; ``FccConfigError`` if refused."""
        if self._fcc is None:
            raise FccConfigError(f"{name}: the FCC lanes are closed")
        self._fcc.set_parameter(name, value)

    def voted_rates(self) -> dict[str, float | None]:
        """``p``, ``q``, ``r`` (rad/s) as the first lane that has voted them voted, wherever it
        computes (empty when no lane has, or an external FCC does not say)."""
        if self._fcc is None:
            return {}
        return self._fcc.voted(self.lane_outputs)

    def lane_alive(self, lane: str) -> bool:
        """Whether ``lane``'s FCC is computing (not killed, not stopped) as far as we know."""
        return self._fcc is not None and self._fcc.alive(lane)

    def lane_loads(self) -> dict[str, float]:
        """Lane processes' p99 step time over their period (empty for lanes inline)."""
        return {} if self._fcc is None else self._fcc.step_loads()

    def lane_summary(self) -> dict[str, Any]:
        """Where the lanes ran, their final health and, for processes, pids and exit codes."""
        summary: dict[str, Any] = {
            "hosting": self.hosting.value,
            "health": {lane: h.value for lane, h in self.manager.lanes.health.items()},
        }
        if self._fcc is not None:
            summary.update(self._fcc.summary())
        return summary

    def stop_lanes(self) -> None:
        """Stop the FCC lanes (processes exit and are reaped); closing later is harmless."""
        if self._fcc is not None:
            self._fcc.close()

    def _garbage_due(self, lane: str, t_s: float) -> bool:
        for fault in self._lane_faults:
            if fault.kind is not FaultKind.GARBAGE_FRAMES or fault.lane != lane:
                continue
            end = math.inf if fault.duration_s is None else fault.t_s + fault.duration_s
            if fault.t_s <= t_s < end:
                return True
        return False

    def _garbage_frame(self, now: float) -> can.Message:
        rng = self._rng
        dlc = rng.randint(0, 8)
        return can.Message(
            timestamp=now,
            arbitration_id=rng.randint(0, 0x7FF),
            is_extended_id=False,
            data=bytes(rng.getrandbits(8) for _ in range(dlc)),
        )

    def receiver_counters(self) -> dict[str, dict[str, int]]:
        """Reject counters of the bench's command receivers, per lane bus."""
        return {lane: receiver.counters() for lane, receiver in self.receivers.items()}

    def close(self) -> None:
        """Shut every bus down; closing twice is harmless."""
        if self._fcc is not None:
            self._fcc.close()
        for bus in self.bench_buses.values():
            bus.shutdown()
        self.bench_buses.clear()


def _file_descriptors(buses: dict[str, can.BusABC]) -> dict[int, str]:
    """``fd -> lane`` when every bus has a file descriptor to select on, else empty."""
    fds: dict[int, str] = {}
    for lane, bus in buses.items():
        try:
            fd = bus.fileno()
        except NotImplementedError:
            return {}
        if not isinstance(fd, int) or fd < 0:
            return {}
        fds[fd] = lane
    return fds


def _channel(scenario: Scenario, id_map: IdMap, lane: str, run_id: int, interface: str) -> str:
    """The lane's bus channel: the ID map's, or a per-run one on the in-process interface."""
    base = id_map.bus.channels.get(lane, f"{scenario.can.channel_prefix}{lane}")
    if interface == "virtual":
        return f"{base}-run{run_id}"
    return base
