"""Builds the run's :class:`~bench.lanes.lane_sets.LaneSet` from the scenario's lane hosting.

Kept out of the rig so the rig only sees the interface: inline lanes on the FCC-side buses,
supervised lane processes, an external FCC on the buses, or an autopilot on the MAVLink HIL
endpoint (``lanes = "external"`` with ``[links.mavlink] hil_enabled = true``).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import can
import msgspec

from bench.fcc.config import FccConfig
from bench.fcc.lane import FccLane
from bench.fcc.laws import ControlLaws
from bench.lanes.inline_lane import InlineFccLanes
from bench.lanes.lane_sets import ExternalLaneSet, FrameSend, InlineLaneSet, LaneSet
from bench.scenario.model import LaneHosting, Scenario
from links.can.idmap import IdMap
from links.can.latency import LatencyTracker
from plant.aircraft import Aircraft

if TYPE_CHECKING:
    from bench.lanes.hil_lanes import StepSource


class LaneSetContext(msgspec.Struct, frozen=True):
    """What every kind of lane set may need from the rig."""

    scenario: Scenario
    hosting: LaneHosting
    fcc_config: FccConfig
    id_map: IdMap
    aircraft: Aircraft
    fcc_dt_s: float
    open_fcc_bus: Callable[[str], can.BusABC]
    send: FrameSend
    latency: LatencyTracker
    step_source: StepSource
    endpoint: str
    run: str
    log_dir: Path | None = None


def build_lane_set(context: LaneSetContext) -> LaneSet:
    """The lane set the scenario asks for (started and ready when this returns)."""
    scenario = context.scenario
    lanes = context.fcc_config.redundancy.architecture.lanes
    if context.hosting is LaneHosting.INLINE:
        inline = InlineFccLanes(
            (FccLane(lane, context.fcc_config, context.fcc_dt_s) for lane in lanes),
            context.id_map,
            context.open_fcc_bus,
        )
        return InlineLaneSet(inline, scenario.faults)
    if context.hosting is LaneHosting.PROCESS:
        # imported only here: zenoh health and parameter channels, the supervisor
        from bench.lanes.process_lane_set import ProcessLaneSet, process_launches
        from bench.lanes.supervisor import LaneLaunch, LaneSupervisor

        def supervisor(launches: Sequence[LaneLaunch]) -> LaneSupervisor:
            return LaneSupervisor(
                launches,
                scenario=str(scenario.path),
                run=context.run,
                endpoint=context.endpoint,
                log_dir=context.log_dir,
            )

        return ProcessLaneSet.start(
            process_launches(lanes, scenario.faults),
            supervisor_factory=supervisor,
            endpoint=context.endpoint,
            run=context.run,
            id_map=context.id_map,
            aircraft=context.aircraft,
            send=context.send,
            faults=scenario.faults,
            laws=ControlLaws(context.fcc_config.laws, context.fcc_dt_s),
            security=scenario.zenoh.security,
        )
    if scenario.mavlink.hil_enabled:
        from bench.lanes.hil_factory import start_hil_lane_set  # only for an autopilot on HIL

        return start_hil_lane_set(context)
    return ExternalLaneSet.create(lanes, context.id_map, context.aircraft, context.send)
