"""Lockstep closed-loop harness for the FCC tests: plant, PCU, AHRS lanes, FCC lanes, manager.

One plant step per tick; every ``plant_hz / fcc_hz`` ticks the AHRS lanes (``plant.ahrs``,
with their noise, biases and injected ``SensorFault``s) sample the truth, each FCC lane
computes, the manager combines, and the demand is held until the next FCC step (so the loop
carries the FCC's sampling delay). The PCU is ``plant.actuator`` stepped every tick.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from msgspec.structs import replace

from bench.fcc.config import FccConfig
from bench.fcc.events import FccEvent
from bench.fcc.lane import FccLane, LaneOutput
from bench.fcc.redundancy import ManagerOutput, RedundancyManager
from bench.fcc.transients import TransientMeter, TransientRecord
from plant.actuator import Actuator
from plant.ahrs import AhrsLane, AhrsLaneConfig, SensorFault
from plant.aircraft import Aircraft
from plant.aircraft_plant import AircraftPlant
from plant.state import AhrsSample, AircraftState, Surfaces

PilotInput = Callable[[float], Surfaces]

IDEAL = AhrsLaneConfig(rate_noise_rad_s=0.0, accel_noise_m_s2=0.0, angle_noise_rad=0.0)
"""A noise-free AHRS lane (for the modal measurements)."""


def step_input(eta_rad: float, t0_s: float = 0.0) -> PilotInput:
    """A tailplane step of ``eta_rad`` at ``t0_s``."""
    return lambda t: Surfaces(eta_rad if t >= t0_s - 1e-12 else 0.0)


@dataclass
class Run:
    """Everything a closed-loop run produced, FCC steps and plant steps separately."""

    fcc_t: list[float] = field(default_factory=list)
    fcc_truth: list[AircraftState] = field(default_factory=list)
    lanes: list[dict[str, LaneOutput]] = field(default_factory=list)
    samples: list[dict[str, AhrsSample | None]] = field(default_factory=list)
    manager: list[ManagerOutput] = field(default_factory=list)
    states: list[AircraftState] = field(default_factory=list)
    events: list[FccEvent] = field(default_factory=list)
    transients: list[TransientRecord] = field(default_factory=list)

    def fcc_q(self) -> np.ndarray:
        """Truth pitch rate at the FCC instants."""
        return np.array([state.q for state in self.fcc_truth])


def simulate(
    aircraft: Aircraft,
    config: FccConfig,
    duration_s: float,
    *,
    plant_hz: float = 1000.0,
    fcc_hz: float = 200.0,
    pilot: PilotInput = lambda t: Surfaces(),
    qbar_pa: float = 38_000.0,
    pcu: bool = True,
    ahrs: Mapping[str, AhrsLaneConfig] | None = None,
    faults: Sequence[tuple[str, SensorFault]] = (),
    seed: int = 0,
    sas_engaged: bool = True,
    x0: Mapping[str, float] | None = None,
) -> Run:
    """Run the loop for ``duration_s`` and return the record (see the module docstring).

    ``ahrs`` gives a lane's error model (default: ``IDEAL``); ``faults`` are (lane, fault).
    """
    ratio = round(plant_hz / fcc_hz)
    assert math.isclose(ratio * fcc_hz, plant_hz)
    dt_plant, dt_fcc = 1.0 / plant_hz, 1.0 / fcc_hz
    plant = AircraftPlant(aircraft, dt_plant)
    state = plant.reset(x0)
    actuators = {axis: Actuator(aircraft.actuators[axis]) for axis in ("eta", "xi", "zeta")}
    architecture = config.redundancy.architecture
    lanes = {name: FccLane(name, config, dt_fcc) for name in architecture.lanes}
    manager = RedundancyManager(config.redundancy)
    meter = TransientMeter(config.transients)
    if not sas_engaged:
        manager.disengage(0.0, "run without SAS")
    sensors = {
        name: AhrsLane(
            name,
            replace((ahrs or {}).get(name, IDEAL), sample_rate_hz=fcc_hz),
            seed=seed + index,
        )
        for index, name in enumerate(architecture.lanes)
    }
    for name, fault in faults:
        sensors[name].inject(fault)
    run = Run()
    demand = Surfaces()
    surfaces = Surfaces()
    for tick in range(round(duration_s * plant_hz)):
        if tick % ratio == 0:
            t = tick * dt_plant
            samples = {name: sensor.sample(state) for name, sensor in sensors.items()}
            stick = pilot(t)
            outputs = {name: lane.step(samples, stick, qbar_pa, t) for name, lane in lanes.items()}
            result = manager.step(
                t,
                dt_fcc,
                stick,
                {name: out.command for name, out in outputs.items()},
                surfaces,
                {name: out.report for name, out in outputs.items()},
            )
            for event in result.events:
                meter.on_event(event)
            demand = result.demand
            run.fcc_t.append(t)
            run.fcc_truth.append(state)
            run.lanes.append(outputs)
            run.samples.append(samples)
            run.manager.append(result)
        if pcu:
            surfaces = Surfaces(
                actuators["eta"].step(demand.eta_rad, dt_plant),
                actuators["xi"].step(demand.xi_rad, dt_plant),
                actuators["zeta"].step(demand.zeta_rad, dt_plant),
            )
        else:
            surfaces = demand
        state = plant.step(dt_plant, surfaces)
        meter.observe(state)
        run.states.append(state)
    meter.finish()
    run.events = list(manager.history)
    run.transients = list(meter.records)
    return run
