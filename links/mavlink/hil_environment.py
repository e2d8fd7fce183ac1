"""What PX4's sensors would see around the simulated aircraft: the standard atmosphere, a fixed
magnetic field, and the flight path integrated from the velocity.

Simple on purpose: the atmosphere is ISA (troposphere and the isothermal layer above it, to
20 km); the magnetic field is one fixed NED vector (gauss) rotated into body axes by the
attitude, not a field model that varies with position (the default is the field near the
default origin, close enough for PX4's arming and EKF checks there; a scenario that moves the
origin gives the field of its place); the position integrates the NED velocity from the origin
on a spherical earth.
"""

from __future__ import annotations

import math

import msgspec

from links.errors import LinkConfigurationError
from plant.kinematics import quaternion_from_euler, rotate_body_to_earth
from plant.state import GRAVITY_M_S2

SEA_LEVEL_PRESSURE_PA = 101_325.0
SEA_LEVEL_TEMPERATURE_K = 288.15
LAPSE_RATE_K_M = 0.0065
TROPOPAUSE_M = 11_000.0
ISA_CEILING_M = 20_000.0
GAS_CONSTANT_J_KG_K = 287.05287
EARTH_RADIUS_M = 6_371_000.0
DEFAULT_FIELD_NED_GAUSS = (0.2137, 0.0112, 0.4296)
"""Near 47.40 N 8.55 E (the default origin): 0.48 G total, inclination 63.5 deg, declination
3 deg east (rounded from the World Magnetic Model)."""


class Atmosphere(msgspec.Struct, frozen=True):
    """ISA static conditions at one altitude."""

    pressure_pa: float
    temperature_k: float

    @property
    def density_kg_m3(self) -> float:
        """Density from the gas law."""
        return self.pressure_pa / (GAS_CONSTANT_J_KG_K * self.temperature_k)


def isa(altitude_m: float) -> Atmosphere:
    """The standard atmosphere at a geopotential altitude (clamped to -1 km .. 20 km)."""
    h = min(max(altitude_m, -1000.0), ISA_CEILING_M)
    exponent = GRAVITY_M_S2 / (GAS_CONSTANT_J_KG_K * LAPSE_RATE_K_M)
    if h <= TROPOPAUSE_M:
        temperature = SEA_LEVEL_TEMPERATURE_K - LAPSE_RATE_K_M * h
        return Atmosphere(
            SEA_LEVEL_PRESSURE_PA * (temperature / SEA_LEVEL_TEMPERATURE_K) ** exponent,
            temperature,
        )
    base = isa(TROPOPAUSE_M)
    scale = GRAVITY_M_S2 / (GAS_CONSTANT_J_KG_K * base.temperature_k)
    return Atmosphere(base.pressure_pa * math.exp(-scale * (h - TROPOPAUSE_M)), base.temperature_k)


def isa_altitude_of_density(density_kg_m3: float) -> float:
    """The ISA altitude (m) where the density is ``density_kg_m3`` (bisection, 0.01 m)."""
    low, high = -1000.0, ISA_CEILING_M
    if not isa(high).density_kg_m3 <= density_kg_m3 <= isa(low).density_kg_m3:
        raise LinkConfigurationError(
            f"density {density_kg_m3} kg/m^3 is outside the standard atmosphere -1..20 km"
        )
    while high - low > 0.01:
        middle = 0.5 * (low + high)
        if isa(middle).density_kg_m3 > density_kg_m3:
            low = middle
        else:
            high = middle
    return 0.5 * (low + high)


def field_in_body_axes(
    field_ned: tuple[float, float, float], phi: float, theta: float, psi: float
) -> tuple[float, float, float]:
    """A fixed NED vector as body axes see it at attitude ``(phi, theta, psi)``."""
    w, x, y, z = quaternion_from_euler(phi, theta, psi)
    # the inverse rotation: earth to body is body to earth of the conjugate
    return rotate_body_to_earth((w, -x, -y, -z), field_ned)


class GeoOrigin(msgspec.Struct, frozen=True):
    """Where the flight starts: latitude and longitude (deg), altitude AMSL (m), and the
    magnetic field there (NED, gauss)."""

    lat_deg: float = 47.397742
    lon_deg: float = 8.545594
    alt_m: float = 488.0
    field_ned_gauss: tuple[float, float, float] = DEFAULT_FIELD_NED_GAUSS

    def __post_init__(self) -> None:
        if not -90.0 < self.lat_deg < 90.0:
            raise LinkConfigurationError(f"origin latitude {self.lat_deg} not in -90..90 deg")
        if not -180.0 <= self.lon_deg <= 180.0:
            raise LinkConfigurationError(f"origin longitude {self.lon_deg} not in -180..180 deg")
        if not -1000.0 <= self.alt_m <= ISA_CEILING_M:
            raise LinkConfigurationError(f"origin altitude {self.alt_m} m not in -1000..20000")


class Position(msgspec.Struct, frozen=True):
    """A point of the flight path: geodetic (deg, deg, m AMSL)."""

    lat_deg: float
    lon_deg: float
    alt_m: float


class FlightPath:
    """The aircraft's position: the NED velocity of each step integrated from the origin
    (the velocity held over the step, rectangle rule: exact for the bench's steps)."""

    def __init__(self, origin: GeoOrigin) -> None:
        self.origin = origin
        self._north_m = 0.0
        self._east_m = 0.0
        self._down_m = 0.0
        self._last_t_s: float | None = None
        self._velocity = (0.0, 0.0, 0.0)

    def advance(self, t_s: float, velocity_ned: tuple[float, float, float]) -> Position:
        """The position at ``t_s`` having flown the previous step's velocity since then."""
        if self._last_t_s is not None and t_s > self._last_t_s:
            dt = t_s - self._last_t_s
            vn, ve, vd = self._velocity
            self._north_m += vn * dt
            self._east_m += ve * dt
            self._down_m += vd * dt
        self._last_t_s = t_s
        self._velocity = velocity_ned
        return self.position

    @property
    def position(self) -> Position:
        """Where the aircraft is now."""
        origin = self.origin
        lat0 = math.radians(origin.lat_deg)
        return Position(
            origin.lat_deg + math.degrees(self._north_m / EARTH_RADIUS_M),
            origin.lon_deg + math.degrees(self._east_m / (EARTH_RADIUS_M * math.cos(lat0))),
            origin.alt_m - self._down_m,
        )


def ned_velocity(
    phi: float, theta: float, psi: float, body_velocity: tuple[float, float, float]
) -> tuple[float, float, float]:
    """A body-axis velocity in NED."""
    return rotate_body_to_earth(quaternion_from_euler(phi, theta, psi), body_velocity)
