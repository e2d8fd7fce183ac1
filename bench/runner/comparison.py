"""The same aircraft flown with the pilot's inputs alone, beside the run: "without SAS"."""

from __future__ import annotations

from collections.abc import Callable

from bench.runner.airframe import Airframe
from bench.scenario.model import Scenario
from bench.scenario.pilot_inputs import pilot_surfaces
from plant.aircraft import Aircraft
from plant.state import AircraftState, Surfaces


class NoSasShadow:
    """A second airframe driven by the pilot input only, stepped beside the run.

    It depends on nothing the run does, so the run steps it whenever it has time to spare
    (:meth:`catch_up`), as long as it is caught up whenever its state is read.
    """

    def __init__(self, aircraft: Aircraft, scenario: Scenario, dt_s: float) -> None:
        self._inputs = scenario.inputs
        self._dt_s = dt_s
        self._airframe = Airframe(aircraft, dt_s)
        self._demand = Surfaces()
        self.steps = 0

    @property
    def state(self) -> AircraftState:
        """The shadow's state after its last step."""
        return self._airframe.state

    def catch_up(self, steps: int, keep_going: Callable[[], bool] = lambda: True) -> bool:
        """Step until ``steps`` steps are done, or until ``keep_going()`` says stop (checked
        before each step); True when caught up."""
        while self.steps < steps:
            if not keep_going():
                return False
            self.advance((self.steps + 1) * self._dt_s)
        return True

    def advance(self, t_s: float) -> None:
        """Advance one plant step ending at ``t_s`` (the state is derived when read)."""
        self.steps += 1
        self._airframe.step(self._demand)
        self._demand = pilot_surfaces(self._inputs, t_s)
