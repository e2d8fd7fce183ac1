"""Pilot input on the wire: surface angles <-> normalised PilotControls (CAN IDs 400-403).

The bench sends the pilot's surface demand to FCCs outside its process as PilotControls,
each axis normalised by that surface's actuator position limit: ``pitch = eta / eta_limit``,
``roll = xi / xi_limit``, ``yaw = zeta / zeta_limit`` (and, for an aircraft with a
collective, ``collective = collective / collective_limit``), clipped to -1..1 (a demand
beyond the limit cannot be flown anyway). A lane multiplies back by the same aircraft's
limits, so an angle survives the trip to float32 precision.
"""

from __future__ import annotations

from links.can.pilot_controls import PilotControls
from plant.aircraft import Aircraft
from plant.state import Surfaces


def _clip(value: float) -> float:
    return max(-1.0, min(1.0, value))


def controls_from_surfaces(pilot: Surfaces, aircraft: Aircraft) -> PilotControls:
    """Normalised controls of the pilot's surface demand (rad) on ``aircraft``."""
    limits = aircraft.actuators
    collective = limits.get("collective")
    lever = 0.0 if collective is None else pilot.collective_rad / collective.limit_rad
    return PilotControls(
        pitch=_clip(pilot.eta_rad / limits["eta"].limit_rad),
        roll=_clip(pilot.xi_rad / limits["xi"].limit_rad),
        yaw=_clip(pilot.zeta_rad / limits["zeta"].limit_rad),
        collective=_clip(lever),
    )


def surfaces_from_controls(controls: PilotControls, aircraft: Aircraft) -> Surfaces:
    """The pilot's surface demand (rad) of normalised ``controls`` on ``aircraft``."""
    limits = aircraft.actuators
    collective = limits.get("collective")
    return Surfaces(
        controls.pitch * limits["eta"].limit_rad,
        controls.roll * limits["xi"].limit_rad,
        controls.yaw * limits["zeta"].limit_rad,
        0.0 if collective is None else controls.collective * collective.limit_rad,
    )
