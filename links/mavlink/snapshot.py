"""What the bench hands the vehicle telemetry each cycle: one frozen snapshot of the vehicle."""

from __future__ import annotations

import msgspec

from plant.state import AhrsSample, AircraftState, Surfaces


class LaneStatus(msgspec.Struct, frozen=True):
    """One AHRS/FCC lane as the ground station sees it."""

    name: str
    healthy: bool


class VehicleSnapshot(msgspec.Struct, frozen=True):
    """The vehicle at bench time ``t_s``.

    ``attitude`` is what to report as the vehicle's attitude, rates and specific force: an
    ``AhrsSample`` (e.g. the voted AHRS output; its quaternion is sent as is) or the plant truth
    ``AircraftState`` (quaternion computed from its Euler angles). ``surfaces`` are the surface
    positions (rad), ``lanes`` the lane health in lane order, ``airspeed_m_s`` the true
    airspeed, ``altitude_m`` and ``climb_rate_m_s`` for the HUD.
    """

    t_s: float
    attitude: AhrsSample | AircraftState
    surfaces: Surfaces
    sas_engaged: bool
    lanes: tuple[LaneStatus, ...]
    airspeed_m_s: float
    altitude_m: float = 0.0
    climb_rate_m_s: float = 0.0

    @property
    def healthy_lanes(self) -> int:
        """How many lanes are healthy."""
        return sum(1 for lane in self.lanes if lane.healthy)
