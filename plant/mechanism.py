"""The lane-summing actuator mechanism: how redundant lane commands become one surface demand.

Each FCC lane drives its own limited-authority series (SAS) actuator; the pilot's input is
added mechanically (lever differential, PHYSICS.md section 8). The lanes' SAS contributions
are combined by averaging (duplex, dual-dual: the actuators push on one summing link) or by
mid-value selection (triplex: the odd man out cannot move the surface). On a passive failure
the summed SAS contribution freezes (the surface stays where it was) while the pilot keeps
full control; on
reversion to manual it is removed, faded linearly over ``fade_s`` (0 removes it in one step).
The result is the demand handed to the power control unit (``plant.actuator``).

A mechanism built with ``collective=True`` also sums the collective channel (a helicopter's
fourth series actuator) the same way; without it the collective demand is the pilot's alone
and no work is spent on that axis.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from enum import StrEnum

from plant.errors import ModelError
from plant.state import Surfaces

_AXES = ("eta_rad", "xi_rad", "zeta_rad")


class LaneSum(StrEnum):
    """How the healthy lanes' SAS contributions are combined."""

    AVERAGE = "average"
    MID_VALUE = "mid_value"


class MechanismMode(StrEnum):
    """Engaged (lanes drive), frozen (passive failure) or manual (pilot alone)."""

    ENGAGED = "engaged"
    FROZEN = "frozen"
    MANUAL = "manual"


def mid_value(values: Sequence[float]) -> float:
    """The middle value; for an even count the mean of the two middle values."""
    if len(values) == 3:
        return mid_of_three(*values)
    if not values:
        raise ModelError("mid-value of no values")
    ordered = sorted(values)
    half = len(ordered) // 2
    if len(ordered) % 2:
        return ordered[half]
    return 0.5 * (ordered[half - 1] + ordered[half])


def mid_of_three(a: float, b: float, c: float) -> float:
    """``sorted((a, b, c))[1]`` by comparisons instead of a sort (the voters' hot path).

    The very same object: of equal values (``0.0`` and ``-0.0``) the one the stable sort puts in
    the middle. With a NaN there is no order, and the sort's answer depends on the comparisons
    its algorithm happens to make, so that case is left to ``sorted`` itself.
    """
    if a != a or b != b or c != c:
        return sorted((a, b, c))[1]
    low, high = (b, a) if b < a else (a, b)
    if c < low:
        return low
    return c if c < high else high


def _mean(values: Sequence[float]) -> float:
    return sum(values) / len(values)


class LaneMechanism:
    """Combines lane commands with the pilot input into the surface demand for the PCU.

    Parameters
    ----------
    lane_sum
        ``AVERAGE`` or ``MID_VALUE`` (see the module docstring).
    fade_s
        Time over which the SAS contribution is removed on reversion to manual (s, >= 0).
    authority
        Optional stroke of the series actuators (rad, per axis, > 0): the combined SAS
        contribution is clamped to it whatever the lanes command. ``None``: no stroke limit.
    collective
        Whether the collective channel is summed too (clamped to ``authority.collective_rad``,
        which may be 0: no collective series actuator).
    """

    def __init__(
        self,
        lane_sum: LaneSum,
        fade_s: float = 0.0,
        authority: Surfaces | None = None,
        *,
        collective: bool = False,
    ) -> None:
        if not (math.isfinite(fade_s) and fade_s >= 0.0):
            raise ModelError(f"fade_s must be a finite number >= 0, got {fade_s!r}")
        if authority is not None and not (
            all(
                math.isfinite(getattr(authority, axis)) and getattr(authority, axis) > 0.0
                for axis in _AXES
            )
            and math.isfinite(authority.collective_rad)
            and authority.collective_rad >= 0.0
        ):
            raise ModelError(
                f"authority must be finite and > 0 on every axis (>= 0 on the collective: "
                f"0 for no collective SAS), got {authority}"
            )
        self.lane_sum = lane_sum
        self.fade_s = fade_s
        self.authority = authority
        self.collective = collective
        self._combine: Callable[[Sequence[float]], float] = (
            mid_value if lane_sum is LaneSum.MID_VALUE else _mean
        )
        self._limits = (
            None if authority is None else (authority.eta_rad, authority.xi_rad, authority.zeta_rad)
        )
        self._collective_limit = math.inf if authority is None else authority.collective_rad
        self._mode = MechanismMode.ENGAGED
        self._sas = Surfaces()
        self._fade_from = Surfaces()
        self._fade_elapsed_s = 0.0

    @property
    def mode(self) -> MechanismMode:
        """The current mode."""
        return self._mode

    @property
    def sas_contribution(self) -> Surfaces:
        """The combined SAS contribution currently added to the pilot input (rad)."""
        return self._sas

    def engage(self) -> None:
        """Let the lanes drive again (from manual or frozen)."""
        self._mode = MechanismMode.ENGAGED

    def freeze(self, at: Surfaces | None = None) -> None:
        """Passive failure: hold the summed SAS contribution.

        By default it holds where it is; ``at`` holds it at a given contribution instead (the
        redundancy manager passes the measured surface minus the pilot input, so that the
        surface stays where it was at the moment of the freeze).
        """
        if self._mode is MechanismMode.ENGAGED:
            self._mode = MechanismMode.FROZEN
            if at is not None:
                self._sas = self._clamp(at.eta_rad, at.xi_rad, at.zeta_rad)
                if self.collective:
                    self._sas = self._with_collective(self._sas, at.collective_rad)

    def revert(self) -> None:
        """Reversion to manual: remove the SAS contribution (faded over ``fade_s``)."""
        if self._mode is not MechanismMode.MANUAL:
            self._mode = MechanismMode.MANUAL
            self._fade_from = self._sas
            self._fade_elapsed_s = 0.0

    def demand(
        self, pilot: Surfaces, lane_demands: Mapping[str, Surfaces], dt_s: float
    ) -> Surfaces:
        """The surface demand for this step.

        ``lane_demands`` are the full surface demands (pilot plus SAS) of the healthy lanes
        only; each lane's SAS contribution is its demand minus ``pilot``. With no lane demand
        in a step the contribution holds its last value (the actuators stay where they are).
        ``dt_s`` advances the fade-out in manual mode.
        """
        if not 0.0 <= dt_s < math.inf:  # also refuses NaN
            raise ModelError(f"dt_s must be a finite number >= 0, got {dt_s!r}")
        if self._mode is MechanismMode.ENGAGED and lane_demands:
            demands = lane_demands.values()
            combine = self._combine
            eta, xi, zeta = pilot.eta_rad, pilot.xi_rad, pilot.zeta_rad
            self._sas = self._clamp(
                combine([d.eta_rad - eta for d in demands]),
                combine([d.xi_rad - xi for d in demands]),
                combine([d.zeta_rad - zeta for d in demands]),
            )
            if self.collective:
                collective = pilot.collective_rad
                self._sas = self._with_collective(
                    self._sas, combine([d.collective_rad - collective for d in demands])
                )
        elif self._mode is MechanismMode.MANUAL:
            self._fade_elapsed_s += dt_s
            remaining = (
                0.0 if self.fade_s == 0.0 else max(0.0, 1.0 - self._fade_elapsed_s / self.fade_s)
            )
            start = self._fade_from
            self._sas = Surfaces(
                start.eta_rad * remaining,
                start.xi_rad * remaining,
                start.zeta_rad * remaining,
                start.collective_rad * remaining,
            )
        sas = self._sas
        if self.collective:
            return Surfaces(
                pilot.eta_rad + sas.eta_rad,
                pilot.xi_rad + sas.xi_rad,
                pilot.zeta_rad + sas.zeta_rad,
                pilot.collective_rad + sas.collective_rad,
            )
        return Surfaces(
            pilot.eta_rad + sas.eta_rad,
            pilot.xi_rad + sas.xi_rad,
            pilot.zeta_rad + sas.zeta_rad,
            pilot.collective_rad,
        )

    def _with_collective(self, sas: Surfaces, collective: float) -> Surfaces:
        """``sas`` with its collective part set, limited to the stroke if any."""
        limit = self._collective_limit
        return Surfaces(sas.eta_rad, sas.xi_rad, sas.zeta_rad, min(max(collective, -limit), limit))

    def _clamp(self, eta: float, xi: float, zeta: float) -> Surfaces:
        """The SAS contribution ``(eta, xi, zeta)``, each axis limited to the stroke if any."""
        if self._limits is None:
            return Surfaces(eta, xi, zeta)
        eta_limit, xi_limit, zeta_limit = self._limits
        return Surfaces(
            min(max(eta, -eta_limit), eta_limit),
            min(max(xi, -xi_limit), xi_limit),
            min(max(zeta, -zeta_limit), zeta_limit),
        )
