"""The airframe: the plant and its PCUs (three, four with a collective), one plant step at a
time.

Shared by the run's rig and the no-SAS shadow, which fly the same aircraft from different
demands.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from plant.actuator import Actuator
from plant.aircraft import Aircraft
from plant.aircraft_plant import AircraftPlant
from plant.state import AircraftState, Surfaces
from plant.state_space_plant import plant_for

if TYPE_CHECKING:  # JSBSim's plant loads only for a JSBSim aircraft: the start-up stays lean
    from plant.jsbsim_plant import JsbsimPlant


class Airframe:
    """The aircraft model (derivatives or matrices) stepped exactly (ZOH), or a JSBSim
    aircraft stepped by JSBSim, behind its actuators (first-order PCUs with rate and position
    limits)."""

    def __init__(self, aircraft: Aircraft, dt_s: float) -> None:
        self.dt_s = dt_s
        self.plant: AircraftPlant | JsbsimPlant
        if aircraft.jsbsim is None:
            self.plant = plant_for(aircraft, dt_s)
        else:
            from plant.jsbsim_plant import JsbsimPlant

            self.plant = JsbsimPlant(aircraft, dt_s)
        self.eta = Actuator(aircraft.actuators["eta"])
        self.xi = Actuator(aircraft.actuators["xi"])
        self.zeta = Actuator(aircraft.actuators["zeta"])
        spec = aircraft.actuators.get("collective")
        self.collective = None if spec is None else Actuator(spec)

    def step(self, demand: Surfaces) -> None:
        """The PCUs follow ``demand`` for one step, then the plant steps on their positions
        (the truth is then at the end of the step)."""
        dt = self.dt_s
        collective = self.collective
        if collective is None:
            positions = Surfaces(
                self.eta.step(demand.eta_rad, dt),
                self.xi.step(demand.xi_rad, dt),
                self.zeta.step(demand.zeta_rad, dt),
            )
        else:
            positions = Surfaces(
                self.eta.step(demand.eta_rad, dt),
                self.xi.step(demand.xi_rad, dt),
                self.zeta.step(demand.zeta_rad, dt),
                collective.step(demand.collective_rad, dt),
            )
        self.plant.advance(dt, positions)

    @property
    def state(self) -> AircraftState:
        """The plant's state after the last step (derived when read)."""
        return self.plant.state

    @property
    def surfaces(self) -> Surfaces:
        """The surface positions (PCU outputs), rad."""
        collective = 0.0 if self.collective is None else self.collective.position_rad
        return Surfaces(
            self.eta.position_rad, self.xi.position_rad, self.zeta.position_rad, collective
        )
