"""An external autopilot on the PX4-compatible MAVLink HIL endpoint, as the run's one lane.

Before the scenario's time 0 the autopilot has been started up and armed
(:func:`links.mavlink.hil_startup.start_up`, run by the lane factory; its report goes into the
summary). Each FCC step the bench sends the step's AHRS samples (one HIL_SENSOR per lane, on
the lane's fixed id) and the truth, stamped with the autopilot's clock; the autopilot answers
with HIL_ACTUATOR_CONTROLS stamped with the ``time_usec`` of the step it computed from. The
reply becomes lane A's ``SurfaceCommand``; its latency is measured on the bench clock alone,
from the send time of that step's lane-A sample to the reply's arrival (the same
``LatencyTracker`` as the CAN lanes). A reply without the armed bit is refused by the
endpoint, and one older than ``stale_after_s`` counts as missing: the output monitor judges
the silence, so a run never passes on a disarmed autopilot.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable, Mapping
from typing import Any

from msgspec.structs import asdict

from bench.fcc.lane import LaneOutput
from bench.fcc.monitors import MonitorReport
from bench.lanes.lane_sets import RemoteLaneSet
from links.can.latency import LatencyTracker
from links.mavlink.hil import HilEndpoint
from links.mavlink.hil_startup import StartUpReport
from links.messages import SurfaceCommand
from plant.state import AhrsSample, AircraftState, Surfaces

HIL_LANE = "A"
_REMEMBERED_STEPS = 512

StepSource = Callable[[], tuple[list[AhrsSample], AircraftState, float]]
"""The samples, truth and bench time of the current step."""


class HilLaneSet(RemoteLaneSet):
    """Lane ``A`` answered over MAVLink HIL (see the module docstring)."""

    def __init__(
        self,
        endpoint: HilEndpoint,
        source: StepSource,
        latency: LatencyTracker,
        start_up: StartUpReport,
        *,
        stale_after_s: float = 0.1,
    ) -> None:
        self.endpoint = endpoint
        self.start_up = start_up
        self._source = source
        self._latency = latency
        self._stale_after_s = stale_after_s
        self._seq_of: OrderedDict[int, int] = OrderedDict()
        self._counted: int | None = None
        self._command: SurfaceCommand | None = None

    @property
    def names(self) -> tuple[str, ...]:
        """The one HIL lane."""
        return (HIL_LANE,)

    def exchange(self, now_s: float, pilot: Surfaces) -> None:
        """Send this step's HIL messages and take in whatever replies arrived."""
        samples, state, t_s = self._source()
        own = next((s for s in samples if s.lane == HIL_LANE), None)
        time_usec = self.endpoint.send_sensors(samples, state, t_s)
        if own is not None:
            self._seq_of[time_usec] = own.seq
            while len(self._seq_of) > _REMEMBERED_STEPS:
                self._seq_of.popitem(last=False)
        reply = self.endpoint.poll()
        if reply is None or reply.time_usec == self._counted:
            return
        if reply.time_usec < self.start_up.scenario_start_usec:
            if self._command is None:  # its armed output at trim, until it answers the scenario
                self._command = SurfaceCommand(HIL_LANE, 0, now_s, reply.surfaces)
            return
        self._counted = reply.time_usec
        seq = self._seq_of.get(reply.time_usec)
        if seq is not None:
            self._latency.note_command_received(HIL_LANE, seq, now_s)
        self._command = SurfaceCommand(HIL_LANE, seq or 0, now_s, reply.surfaces)

    def commands(self, now_s: float) -> dict[str, SurfaceCommand | None]:
        """Lane A's latest reply as a command, None once older than ``stale_after_s``."""
        command = self._command
        if command is None or now_s - command.t_s > self._stale_after_s:
            return {HIL_LANE: None}
        return {HIL_LANE: command}

    def reports(self, outputs: Mapping[str, LaneOutput | None]) -> dict[str, MonitorReport]:
        """An autopilot reports nothing to the bench."""
        return {}

    def alive(self, lane: str) -> bool:
        """True while the autopilot is connected."""
        return self.endpoint.connected

    def apply_faults(self, t_s: float) -> None:
        """No lane faults on an FCC that is not ours."""

    def summary(self) -> dict[str, Any]:
        """The HIL exchange counters (replies, stale, rejected, disarmed, ...) and what the
        start-up took."""
        return {"hil": {**asdict(self.endpoint.counters), "start_up": self.start_up.to_dict()}}

    def close(self) -> None:
        """Close the HIL socket; twice is harmless."""
        self.endpoint.close()
