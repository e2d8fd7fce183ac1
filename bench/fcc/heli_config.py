"""Settings of the helicopter SAS (``[fcc.laws.helicopter]``), SI inside, degrees in the file.

Gearings are "rad of blade angle per rad of attitude" (the same number in degrees per
degree) and "rad per rad/s" (seconds, degrees per degree per second). The table::

    [fcc.laws.helicopter]
    notches = true                 # false: every notch out (to measure what they remove)
    rotor_harmonics_hz = [22.67, 45.33]   # blade passage and multiples: one notch each
    notch_width_hz = 4.0
    notch_depth_db = 30.0
    crossover_hz = 0.5             # the SAS crossover the filter responses are reported at
    [fcc.laws.helicopter.pitch]    # attitude_gain inside +-inner_deg, outer_gain out to
                                   # +-hold_deg (held beyond), rate_gain, stick_gain,
                                   # stick_lag_s, trim_deg, authority_deg
    [fcc.laws.helicopter.roll]     # attitude_gain, hold_deg (7), washout_s, rate_gain,
                                   # stick_gain, stick_lag_s, lag_plane_hz (0: none),
                                   # lead_s, lag_s (phase advance; 0: none), authority_deg
    [fcc.laws.helicopter.yaw]      # rate_gain, lateral_accel_gain (deg per m/s^2), authority_deg
    [fcc.laws.helicopter.collective]   # nz_gain (deg of collective per g), lag_s,
                                       # authority_deg; no table: no collective law

The collective law flies only on an aircraft with a collective channel; its authority is the
collective series actuator's stroke.
"""

from __future__ import annotations

import math

import msgspec

from bench.errors import FccConfigError
from bench.fcc.config import NotchConfig
from bench.scenario.toml_table import TomlTable

_DEG = math.radians(1.0)


class HeliPitchConfig(msgspec.Struct, frozen=True):
    """Pitch attitude and rate feedback, two-slope gearing, stick cancellation, trim null."""

    attitude_gain: float = 0.4
    outer_gain: float = 0.15
    inner_rad: float = 5.0 * _DEG
    hold_rad: float = 18.0 * _DEG
    rate_gain_s: float = 0.12
    stick_gain: float = 1.0
    stick_lag_s: float = 0.3
    trim_rad: float = 0.0
    authority_rad: float = 3.0 * _DEG

    def __post_init__(self) -> None:
        if not 0.0 < self.inner_rad < self.hold_rad:
            raise FccConfigError("laws.helicopter.pitch: need 0 < inner_deg < hold_deg")
        if abs(self.trim_rad) >= self.authority_rad:
            raise FccConfigError("laws.helicopter.pitch.trim_deg: must lie inside the authority")


class HeliRollConfig(msgspec.Struct, frozen=True):
    """Roll attitude held to ``hold_rad``, then rate command with the excess washed out."""

    attitude_gain: float = 0.15
    hold_rad: float = 7.0 * _DEG
    washout_s: float = 5.0
    rate_gain_s: float = 0.03
    stick_gain: float = 1.0
    stick_lag_s: float = 0.3
    lag_plane_rad_s: float = 0.0
    lead_s: float = 0.0
    lag_s: float = 0.0
    authority_rad: float = 2.0 * _DEG

    def __post_init__(self) -> None:
        if (self.lead_s > 0.0) != (self.lag_s > 0.0) or self.lag_s > self.lead_s:
            raise FccConfigError(
                "laws.helicopter.roll: a phase advance needs lead_s > lag_s > 0 (or both 0)"
            )


class HeliYawConfig(msgspec.Struct, frozen=True):
    """Yaw-rate damping through the notches, optional lateral acceleration."""

    rate_gain_s: float = 0.3
    lateral_accel_gain: float = 0.0
    authority_rad: float = 5.0 * _DEG


class HeliCollectiveConfig(msgspec.Struct, frozen=True):
    """Normal acceleration through a lag onto the collective: ``sas = -K lag(nz - nz_datum)``
    (``nz_gain_rad_per_g`` is K), resisting heave accelerations."""

    nz_gain_rad_per_g: float = 10.0 * _DEG
    lag_s: float = 0.5
    authority_rad: float = 2.0 * _DEG


class HeliSasConfig(msgspec.Struct, frozen=True):
    """The helicopter SAS of one lane; ``notches`` lists every rotor-harmonic notch."""

    pitch: HeliPitchConfig = msgspec.field(default_factory=HeliPitchConfig)
    roll: HeliRollConfig = msgspec.field(default_factory=HeliRollConfig)
    yaw: HeliYawConfig = msgspec.field(default_factory=HeliYawConfig)
    collective: HeliCollectiveConfig | None = None
    """The collective law, when the scenario has one."""
    notches: tuple[NotchConfig, ...] = ()
    lag_plane_notch: NotchConfig | None = None
    crossover_hz: float = 0.5
    """Where the filters' phase cost is reported (the design's attitude-loop crossover)."""
    rotor_harmonics_hz: tuple[float, ...] = ()
    """The harmonics the notches are for (kept, for the reports, when the notches are off)."""


def heli_sas_config(table: TomlTable) -> HeliSasConfig:
    """Read ``[fcc.laws.helicopter]`` (see the module docstring)."""
    enabled = table.boolean("notches", True)
    harmonics = table.numbers("rotor_harmonics_hz", ())
    if any(f <= 0.0 for f in harmonics):
        table.fail("rotor_harmonics_hz", f"expected frequencies > 0 Hz, got {harmonics}")
    width = 2.0 * math.pi * table.number("notch_width_hz", 4.0, positive=True)
    depth = 10.0 ** (-table.number("notch_depth_db", 30.0, positive=True) / 20.0)
    crossover_hz = table.number("crossover_hz", 0.5, positive=True)
    notches = tuple(NotchConfig(2.0 * math.pi * f, width, depth) for f in harmonics)

    def deg(
        t: TomlTable,
        key: str,
        default_rad: float,
        *,
        positive: bool = False,
        minimum: float | None = None,
    ) -> float:
        return t.number(key, default_rad / _DEG, positive=positive, minimum=minimum) * _DEG

    p, pd = table.table("pitch"), HeliPitchConfig()
    pitch = HeliPitchConfig(
        attitude_gain=p.number("attitude_gain", pd.attitude_gain, minimum=0.0),
        outer_gain=p.number("outer_gain", pd.outer_gain, minimum=0.0),
        inner_rad=deg(p, "inner_deg", pd.inner_rad, positive=True),
        hold_rad=deg(p, "hold_deg", pd.hold_rad, positive=True),
        rate_gain_s=p.number("rate_gain", pd.rate_gain_s, minimum=0.0),
        stick_gain=p.number("stick_gain", pd.stick_gain, minimum=0.0),
        stick_lag_s=p.number("stick_lag_s", pd.stick_lag_s, positive=True),
        trim_rad=deg(p, "trim_deg", pd.trim_rad),
        authority_rad=deg(p, "authority_deg", pd.authority_rad, positive=True),
    )
    p.finish()
    r, rd = table.table("roll"), HeliRollConfig()
    lag_plane_hz = r.number("lag_plane_hz", 0.0, minimum=0.0)
    roll = HeliRollConfig(
        attitude_gain=r.number("attitude_gain", rd.attitude_gain, minimum=0.0),
        hold_rad=deg(r, "hold_deg", rd.hold_rad, positive=True),
        washout_s=r.number("washout_s", rd.washout_s, positive=True),
        rate_gain_s=r.number("rate_gain", rd.rate_gain_s, minimum=0.0),
        stick_gain=r.number("stick_gain", rd.stick_gain, minimum=0.0),
        stick_lag_s=r.number("stick_lag_s", rd.stick_lag_s, positive=True),
        lag_plane_rad_s=2.0 * math.pi * lag_plane_hz,
        lead_s=r.number("lead_s", rd.lead_s, minimum=0.0),
        lag_s=r.number("lag_s", rd.lag_s, minimum=0.0),
        authority_rad=deg(r, "authority_deg", rd.authority_rad, positive=True),
    )
    r.finish()
    y, yd = table.table("yaw"), HeliYawConfig()
    yaw = HeliYawConfig(
        rate_gain_s=y.number("rate_gain", yd.rate_gain_s, minimum=0.0),
        lateral_accel_gain=y.number("lateral_accel_gain", 0.0) * _DEG,
        authority_rad=deg(y, "authority_deg", yd.authority_rad, positive=True),
    )
    y.finish()
    collective = None
    if table.has("collective"):
        c, cd = table.table("collective"), HeliCollectiveConfig()
        collective = HeliCollectiveConfig(
            nz_gain_rad_per_g=deg(c, "nz_gain", cd.nz_gain_rad_per_g, minimum=0.0),
            lag_s=c.number("lag_s", cd.lag_s, positive=True),
            authority_rad=deg(c, "authority_deg", cd.authority_rad, positive=True),
        )
        c.finish()
    table.finish()
    lag_plane = NotchConfig(roll.lag_plane_rad_s, width, depth) if lag_plane_hz > 0.0 else None
    if not enabled:
        notches, lag_plane = (), None
    return HeliSasConfig(pitch, roll, yaw, collective, notches, lag_plane, crossover_hz, harmonics)
