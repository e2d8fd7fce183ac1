"""The default scenario's models with no wire: what the simulation itself costs per second.

One plant (no no-SAS shadow), its three actuators, the three AHRS lane models and the three
FCC lanes' control laws and monitors, stepped at the scenario's rates, each lane handed the
samples directly. No CAN, no codecs, no redundancy manager, no logs, no telemetry: a part of
what the rig must do in every simulated second besides moving its frames, so its cost is a
floor under the rig's own.
"""

from __future__ import annotations

import time

from msgspec.structs import replace

from bench.benchmarks.rig_runs import DEFAULT_SCENARIO
from bench.fcc.lane import FccLane
from bench.run_description import describe
from bench.runner.airframe import Airframe
from bench.runner.frame_schedule import FrameSchedule
from bench.scenario.loader import load_scenario
from bench.scenario.pilot_inputs import pilot_surfaces
from plant.ahrs import AhrsLane
from plant.state import AhrsSample, Surfaces


def models_only_ms_per_sim_s(sim_s: float) -> float:
    """Wall milliseconds per simulated second of the models alone (see the module)."""
    description = describe(load_scenario(DEFAULT_SCENARIO))
    scenario, rates, lanes = description.scenario, description.rates, description.lanes
    schedule = FrameSchedule.of(rates, lanes)
    airframe = Airframe(description.aircraft, schedule.dt_s)
    ahrs_config = replace(scenario.ahrs, sample_rate_hz=rates.ahrs_hz)  # as the rig does
    ahrs = {lane: AhrsLane(lane, ahrs_config, seed=index) for index, lane in enumerate(lanes)}
    fcc = {lane: FccLane(lane, description.fcc, schedule.fcc_dt_s) for lane in lanes}
    qbar_pa = description.qbar_pa
    samples: dict[str, AhrsSample | None] = dict.fromkeys(lanes)
    demand = Surfaces()
    cycles = round(sim_s * rates.plant_hz)
    start = time.perf_counter()
    for k in range(cycles):
        t_s = (k + 1) * schedule.dt_s
        airframe.step(demand)
        pilot = pilot_surfaces(scenario.inputs, t_s)
        if schedule.ahrs_due(k):
            state = airframe.state
            for lane, model in ahrs.items():
                samples[lane] = model.sample(state)
        if k % schedule.fcc_every == 0:
            for fcc_lane in fcc.values():  # the last lane's command drives the surfaces
                output = fcc_lane.step(samples, pilot, qbar_pa, t_s)
                if output.command is not None:
                    demand = output.command.surfaces
    return (time.perf_counter() - start) * 1e3 / sim_s
