"""The monitor-tick messages of ``run.mcap`` and the live Foxglove view: ``/timing``,
``/latency/<link>``, ``/lanes`` and ``/fcc/<lane>``, taken from the rig at the tick.

They are built in the cycles' slack (the run loop queues :func:`record_tick` as a side
task), each about as costly as the zenoh monitor's messages of the same tick.
"""

from __future__ import annotations

import math
from typing import Any

from bench.fcc.lane import LaneOutput
from bench.recording.mcap_process import RecordingProcess
from bench.runner.rig import BenchRig
from bench.runner.tick_figures import TickFigures
from plant.state import Surfaces


def _degrees(surfaces: Surfaces) -> dict[str, float]:
    return {
        "eta_deg": math.degrees(surfaces.eta_rad),
        "xi_deg": math.degrees(surfaces.xi_rad),
        "zeta_deg": math.degrees(surfaces.zeta_rad),
    }


def fcc_payload(output: LaneOutput | None) -> dict[str, Any]:
    """One FCC lane's last step: its command, the laws' SAS parts and saturated axes, the
    scheduled pitch gearing, the monitor's suspects and failed lanes (``null``s when the
    lane computes elsewhere or has not stepped)."""
    if output is None:
        return {
            "command_deg": None,
            "sas_deg": None,
            "saturated": [],
            "pitch_gain_s": None,
            "suspects": [],
            "failed": [],
        }
    laws, report = output.laws, output.report
    return {
        "command_deg": None if output.command is None else _degrees(output.command.surfaces),
        "sas_deg": None if laws is None else _degrees(laws.sas),
        "saturated": [] if laws is None else sorted(laws.saturated),
        "pitch_gain_s": None if laws is None else laws.pitch_gain_s,
        "suspects": [
            {"lane": s.lane, "signal": s.signal, "count": s.count} for s in report.suspects
        ],
        "failed": sorted(report.failed),
    }


def record_tick(recording: RecordingProcess, rig: BenchRig, figures: TickFigures) -> None:
    """Hand one monitor tick's messages to the recording process (the percentiles from
    ``figures``, shared with the zenoh monitor's messages of the same tick)."""
    t_s = rig.state.t_s
    recording.tick("/timing", t_s, figures.timing())
    for lane in rig.lanes:
        recording.tick(f"/latency/can_{lane}", t_s, figures.latency(lane))
    health = rig.manager.lanes.health
    recording.tick(
        "/lanes",
        t_s,
        {
            "sas": rig.sas_state.value,
            "lanes": {
                lane: {"status": health[lane].value, "alive": rig.lane_alive(lane)}
                for lane in rig.lanes
            },
        },
    )
    for lane in rig.lanes:
        recording.tick(f"/fcc/{lane}", t_s, fcc_payload(rig.lane_outputs.get(lane)))
