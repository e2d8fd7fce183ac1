"""Stability-augmentation laws of one FCC lane (PHYSICS.md section 8).

Each damper is a discrete-time object built for a fixed step ``dt_s`` (the FCC period, whose
filters are discretised once at construction) and keeps its own state between ``update``
calls, so the same object runs in lockstep and in real time:

* pitch rate damper ``eta = delta_pilot − G_q(qbar) q`` with the gearing scheduled by
  dynamic pressure (``GainSchedule``);
* roll rate damper ``xi = delta_pilot − G_p p``;
* yaw damper ``zeta = delta_pilot − G_r BP(s) r`` through a washout band-pass, so a steady turn
  rate is not opposed;
* optionally a structural notch on each rate before the gearing.

The SAS contribution (``− G x``) is clamped to the law's authority; ``saturated`` says so.
"""

from __future__ import annotations

import math

import msgspec
from msgspec.structs import replace

from bench.errors import FccConfigError
from bench.fcc.config import (
    ControlLawConfig,
    NotchConfig,
    PitchLawConfig,
    RollLawConfig,
    YawLawConfig,
)
from bench.fcc.filters import DiscreteFilter, notch_filter, washout_bandpass
from plant.state import Surfaces

MAX_GAIN_S = 5.0
"""Upper bound accepted for any gearing set at run time (s, i.e. deg per deg/s)."""
MAX_AUTHORITY_RAD = math.radians(30.0)
"""Upper bound accepted for any SAS authority set at run time."""


class LawOutput(msgspec.Struct, frozen=True):
    """One damper's output: the surface demand, its SAS part and whether that part clipped."""

    surface_rad: float
    sas_rad: float
    saturated: bool


LawStep = tuple[float, float, bool]
"""A ``LawOutput``'s fields as a plain tuple (what the per-step path passes on)."""


def _limited(delta_pilot_rad: float, sas_rad: float, authority_rad: float) -> LawStep:
    # min(max(sas, -authority), authority) by the builtins' own comparisons, minus their calls
    low = -authority_rad
    clipped = low if low > sas_rad else sas_rad
    clipped = authority_rad if authority_rad < clipped else clipped
    return delta_pilot_rad + clipped, clipped, clipped != sas_rad


def _notch(notch: NotchConfig | None, dt_s: float, axis: str) -> DiscreteFilter | None:
    return None if notch is None else notch_filter(notch, dt_s, f"laws.{axis}.notch.freq")


class PitchRateDamper:
    """``eta = delta_pilot − G_q(qbar) · notch(q)``, SAS part limited to the authority."""

    def __init__(self, config: PitchLawConfig, dt_s: float) -> None:
        self.config = config
        self.dt_s = dt_s
        self._notch = _notch(config.notch, dt_s, "pitch")
        self.gain_s = config.schedule.gain_at(0.0)

    def update(self, q_rad_s: float, delta_pilot_rad: float, qbar_pa: float) -> LawOutput:
        """One FCC step: measured pitch rate, pilot tailplane input, dynamic pressure."""
        return LawOutput(*self.step(q_rad_s, delta_pilot_rad, qbar_pa))

    def step(self, q_rad_s: float, delta_pilot_rad: float, qbar_pa: float) -> LawStep:
        """``update`` without building its ``LawOutput``."""
        rate = q_rad_s if self._notch is None else self._notch.update(q_rad_s)
        self.gain_s = self.config.schedule.gain_at(qbar_pa)
        return _limited(delta_pilot_rad, -self.gain_s * rate, self.config.authority_rad)


class RollRateDamper:
    """``xi = delta_pilot − G_p · notch(p)``, SAS part limited to the authority."""

    def __init__(self, config: RollLawConfig, dt_s: float) -> None:
        self.config = config
        self.dt_s = dt_s
        self._notch = _notch(config.notch, dt_s, "roll")

    def update(self, p_rad_s: float, delta_pilot_rad: float) -> LawOutput:
        """One FCC step: measured roll rate and pilot aileron input."""
        return LawOutput(*self.step(p_rad_s, delta_pilot_rad))

    def step(self, p_rad_s: float, delta_pilot_rad: float) -> LawStep:
        """``update`` without building its ``LawOutput``."""
        rate = p_rad_s if self._notch is None else self._notch.update(p_rad_s)
        return _limited(delta_pilot_rad, -self.config.gain_s * rate, self.config.authority_rad)


class YawDamper:
    """``zeta = delta_pilot − G_r · BP(notch(r))``, SAS part limited to the authority."""

    def __init__(self, config: YawLawConfig, dt_s: float) -> None:
        self.config = config
        self.dt_s = dt_s
        self._notch = _notch(config.notch, dt_s, "yaw")
        self._bandpass = washout_bandpass(config.washout_rad_s, config.cutoff_rad_s, dt_s)

    def update(self, r_rad_s: float, delta_pilot_rad: float) -> LawOutput:
        """One FCC step: measured yaw rate and pilot rudder input."""
        return LawOutput(*self.step(r_rad_s, delta_pilot_rad))

    def step(self, r_rad_s: float, delta_pilot_rad: float) -> LawStep:
        """``update`` without building its ``LawOutput``."""
        rate = r_rad_s if self._notch is None else self._notch.update(r_rad_s)
        washed = self._bandpass.update(rate)
        return _limited(delta_pilot_rad, -self.config.gain_s * washed, self.config.authority_rad)


class LawsOutput(msgspec.Struct, frozen=True):
    """All three dampers: surface demands, SAS parts, saturated axes, scheduled G_q."""

    surfaces: Surfaces
    sas: Surfaces
    saturated: frozenset[str]
    pitch_gain_s: float


_Dampers = tuple[PitchRateDamper, RollRateDamper, YawDamper]
"""Pitch, roll and yaw dampers, in that order."""


class ControlLaws:
    """The three dampers of one lane, with run-time parameters (for MAVLink PARAM_SET).

    Parameter names (``parameters()``; values SI: gearings in s, corners in rad/s,
    authorities in rad): ``SAS_Q_GAIN1``.. (one per schedule breakpoint), ``SAS_Q_AUTH``,
    ``SAS_P_GAIN``, ``SAS_P_AUTH``, ``SAS_R_GAIN``, ``SAS_R_WASH``, ``SAS_R_CUT``,
    ``SAS_R_AUTH``. A change rebuilds that one damper (its filter state restarts at zero).
    """

    def __init__(self, config: ControlLawConfig, dt_s: float) -> None:
        self.dt_s = dt_s
        self.pitch = PitchRateDamper(config.pitch, dt_s)
        self.roll = RollRateDamper(config.roll, dt_s)
        self.yaw = YawDamper(config.yaw, dt_s)

    @property
    def config(self) -> ControlLawConfig:
        """The settings currently in force."""
        return ControlLawConfig(self.pitch.config, self.roll.config, self.yaw.config)

    def update(self, p: float, q: float, r: float, pilot: Surfaces, qbar_pa: float) -> LawsOutput:
        """One FCC step from voted body rates (rad/s), pilot inputs and dynamic pressure."""
        eta, eta_sas, eta_saturated = self.pitch.step(q, pilot.eta_rad, qbar_pa)
        xi, xi_sas, xi_saturated = self.roll.step(p, pilot.xi_rad)
        zeta, zeta_sas, zeta_saturated = self.yaw.step(r, pilot.zeta_rad)
        saturated: frozenset[str] = frozenset()
        if eta_saturated or xi_saturated or zeta_saturated:
            hits = (("eta", eta_saturated), ("xi", xi_saturated), ("zeta", zeta_saturated))
            saturated = frozenset(axis for axis, hit in hits if hit)
        return LawsOutput(
            Surfaces(eta, xi, zeta, pilot.collective_rad),  # the dampers fly no collective
            Surfaces(eta_sas, xi_sas, zeta_sas),
            saturated,
            self.pitch.gain_s,
        )

    def parameters(self) -> dict[str, float]:
        """Every run-time parameter and its current value (SI)."""
        pitch, roll, yaw = self.pitch.config, self.roll.config, self.yaw.config
        values = {
            f"SAS_Q_GAIN{index + 1}": gain for index, gain in enumerate(pitch.schedule.gains_s)
        }
        values.update(
            {
                "SAS_Q_AUTH": pitch.authority_rad,
                "SAS_P_GAIN": roll.gain_s,
                "SAS_P_AUTH": roll.authority_rad,
                "SAS_R_GAIN": yaw.gain_s,
                "SAS_R_WASH": yaw.washout_rad_s,
                "SAS_R_CUT": yaw.cutoff_rad_s,
                "SAS_R_AUTH": yaw.authority_rad,
            }
        )
        return values

    def set_gain(self, name: str, value: float) -> None:
        """Set one parameter (see the class docstring); ``FccConfigError`` names a bad one."""
        self.pitch, self.roll, self.yaw = self._dampers_with(name, value)

    def check_gain(self, name: str, value: float) -> None:
        """Whether :meth:`set_gain` would take ``value``: ``FccConfigError`` naming why not,
        nothing changed either way (a ground station's value is judged before it is echoed)."""
        self._dampers_with(name, value)

    def _dampers_with(self, name: str, value: float) -> _Dampers:
        """The three dampers with parameter ``name`` at ``value`` (the one it belongs to
        rebuilt, its filter state at zero); ``FccConfigError`` names a bad name or value."""
        current = self.parameters()
        if name not in current:
            raise FccConfigError(f"{name}: unknown parameter (known: {', '.join(current)})")
        if not math.isfinite(value):
            raise FccConfigError(f"{name}: must be finite, got {value!r}")
        if "GAIN" in name and not 0.0 <= value <= MAX_GAIN_S:
            raise FccConfigError(f"{name}: gearing must lie in [0, {MAX_GAIN_S}] s, got {value}")
        if name.endswith("_AUTH") and not 0.0 < value <= MAX_AUTHORITY_RAD:
            raise FccConfigError(
                f"{name}: authority must lie in (0, {MAX_AUTHORITY_RAD:.4f}] rad, got {value}"
            )
        try:
            return self._rebuilt(name, value)
        except FccConfigError as exc:
            raise FccConfigError(f"{name}: {exc}") from exc

    def _rebuilt(self, name: str, value: float) -> _Dampers:
        pitch, roll, yaw = self.pitch.config, self.roll.config, self.yaw.config
        dt = self.dt_s
        if name.startswith("SAS_Q_GAIN"):
            index = int(name.removeprefix("SAS_Q_GAIN")) - 1
            schedule = pitch.schedule.with_gain(index, value)
            return PitchRateDamper(replace(pitch, schedule=schedule), dt), self.roll, self.yaw
        if name == "SAS_Q_AUTH":
            return PitchRateDamper(replace(pitch, authority_rad=value), dt), self.roll, self.yaw
        if name == "SAS_P_GAIN":
            return self.pitch, RollRateDamper(replace(roll, gain_s=value), dt), self.yaw
        if name == "SAS_P_AUTH":
            return self.pitch, RollRateDamper(replace(roll, authority_rad=value), dt), self.yaw
        if name == "SAS_R_GAIN":
            yaw = replace(yaw, gain_s=value)
        elif name == "SAS_R_WASH":
            yaw = replace(yaw, washout_rad_s=value)
        elif name == "SAS_R_CUT":
            yaw = replace(yaw, cutoff_rad_s=value)
        else:
            yaw = replace(yaw, authority_rad=value)
        return self.pitch, self.roll, YawDamper(yaw, dt)
