"""The default scenario's models with no wire: what the simulation itself costs per second.

One plant (no no-SAS shadow), its three actuators, the three AHRS lane models and the three
FCC lanes' control laws and monitors, stepped at the scenario's rates, each lane handed the
samples directly. No CAN, no codecs, no redundancy manager, no logs, no telemetry: a part of
what the rig must do in every simulated second besides moving its frames, so its cost is a
floor under the rig's own.
"""

from __future__ import annotations

import time
from dataclasses import replace

from bench.benchmarks.rig_runs import DEFAULT_SCENARIO
from bench.fcc.config import load_fcc_config
from bench.fcc.lane import FccLane
from bench.paths import configs_dir
from bench.runner.rig import SEA_LEVEL_DENSITY_KG_M3
from bench.scenario.loader import load_scenario
from bench.scenario.pilot_inputs import pilot_surfaces
from plant.actuator import Actuator
from plant.ahrs import AhrsLane
from plant.aircraft import load_aircraft
from plant.aircraft_plant import AircraftPlant
from plant.state import AhrsSample, Surfaces


def models_only_ms_per_sim_s(sim_s: float) -> float:
    """Wall milliseconds per simulated second of the models alone (see the module)."""
    scenario = load_scenario(DEFAULT_SCENARIO)
    aircraft = load_aircraft(scenario.aircraft, configs_dir() / "aircraft")
    config = load_fcc_config(scenario.fcc, scenario.path, scenario.architecture)
    rates = scenario.rates
    dt_s = 1.0 / rates.plant_hz
    fcc_every = round(rates.plant_hz / rates.fcc_hz)
    ahrs_every = round(rates.plant_hz / rates.ahrs_hz)
    lanes = config.redundancy.architecture.lanes
    plant = AircraftPlant(aircraft, dt_s)
    eta, xi, zeta = (Actuator(aircraft.actuators[axis]) for axis in ("eta", "xi", "zeta"))
    ahrs_config = replace(scenario.ahrs, sample_rate_hz=rates.ahrs_hz)  # as the rig does
    ahrs = {lane: AhrsLane(lane, ahrs_config, seed=index) for index, lane in enumerate(lanes)}
    fcc = {lane: FccLane(lane, config, 1.0 / rates.fcc_hz) for lane in lanes}
    rho = aircraft.trim.rho_kg_m3 or SEA_LEVEL_DENSITY_KG_M3
    qbar_pa = 0.5 * rho * aircraft.trim.U0_m_s**2
    samples: dict[str, AhrsSample | None] = dict.fromkeys(lanes)
    demand = Surfaces()
    cycles = round(sim_s * rates.plant_hz)
    start = time.perf_counter()
    for k in range(cycles):
        t_s = (k + 1) * dt_s
        positions = Surfaces(
            eta.step(demand.eta_rad, dt_s),
            xi.step(demand.xi_rad, dt_s),
            zeta.step(demand.zeta_rad, dt_s),
        )
        plant.advance(dt_s, positions)
        pilot = pilot_surfaces(scenario.inputs, t_s)
        if k % ahrs_every == 0:
            state = plant.state
            for lane, model in ahrs.items():
                samples[lane] = model.sample(state)
        if k % fcc_every == 0:
            for fcc_lane in fcc.values():  # the last lane's command drives the surfaces
                output = fcc_lane.step(samples, pilot, qbar_pa, t_s)
                if output.command is not None:
                    demand = output.command.surfaces
    return (time.perf_counter() - start) * 1e3 / sim_s
