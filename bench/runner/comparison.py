"""The same aircraft flown with the pilot's inputs alone, beside the run: "without SAS"."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import msgspec

from bench.recording.signals import STATE_COLUMNS
from bench.runner.airframe import Airframe
from bench.scenario.pilot_inputs import PilotInput, pilot_surfaces
from plant.aircraft import Aircraft
from plant.state import AircraftState, Surfaces


class ShadowJob(msgspec.Struct, frozen=True):
    """What the shadow flies: the aircraft (a shipped name or a file, loaded again here), the
    pilot's inputs, the plant step, and the rows wanted (one every ``record_every`` steps,
    ``rows`` of them)."""

    aircraft: str
    inputs: tuple[PilotInput, ...]
    dt_s: float
    record_every: int
    rows: int


class NoSasShadow:
    """A second airframe driven by the pilot input only, stepped beside the run.

    It depends on nothing the run does, so the run steps it whenever it has time to spare
    (:meth:`catch_up`), as long as it is caught up whenever its state is read.
    """

    def __init__(self, aircraft: Aircraft, inputs: Sequence[PilotInput], dt_s: float) -> None:
        self._inputs = tuple(inputs)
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


NOSAS_COLUMNS = (*STATE_COLUMNS, "eta_deg")


def truth_columns(state: AircraftState) -> dict[str, float]:
    """The truth columns of ``signals.csv`` (display units) for ``state``."""
    deg = math.degrees
    return {
        "q_dps": deg(state.q),
        "theta_deg": deg(state.theta),
        "alpha_deg": deg(state.alpha),
        "nz_g": state.nz_g,
        "p_dps": deg(state.p),
        "r_dps": deg(state.r),
        "phi_deg": deg(state.phi),
        "beta_deg": deg(state.beta),
        "eta_deg": deg(state.surfaces.eta_rad),
        "xi_deg": deg(state.surfaces.xi_rad),
        "zeta_deg": deg(state.surfaces.zeta_rad),
    }


def nosas_values(state: AircraftState) -> tuple[float, ...]:
    """The shadow's ``*_nosas`` columns of ``signals.csv`` (``NOSAS_COLUMNS`` order)."""
    columns = truth_columns(state)
    return tuple(columns[name] for name in NOSAS_COLUMNS)
