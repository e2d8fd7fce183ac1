"""Rotor vibration as the AHRS sees it: harmonics of the blade-passage frequency.

A main rotor of ``N_b`` blades turning at ``Omega`` shakes the airframe at the blade-passage
frequency ``N_b Omega`` and its multiples (the ``N_b``-per-rev family). The strap-down gyros
read it on the body rates and the attitude outputs carry it too, each lane with its own
amplitude and phase (its mounting). Harmonic ``k`` adds
``scale_lane * A_axis * sin(k N_b Omega t + phase + phase_lane)`` to each axis.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from types import MappingProxyType

import msgspec

from plant.errors import ModelError


class LaneShift(msgspec.Struct, frozen=True):
    """One lane's amplitude scale and extra phase (rad) of a harmonic."""

    scale: float = 1.0
    phase_rad: float = 0.0


class RotorHarmonic(msgspec.Struct, frozen=True):
    """Harmonic ``multiple`` x blade passage: amplitudes per axis (rad/s for ``p, q, r``, rad
    for ``phi, theta``), phase, and lane shifts (lanes not named use scale 1, phase 0)."""

    multiple: int
    rate_rad_s: tuple[float, float, float] = (0.0, 0.0, 0.0)
    attitude_rad: tuple[float, float] = (0.0, 0.0)
    phase_rad: float = 0.0
    lanes: Mapping[str, LaneShift] = msgspec.field(default_factory=lambda: MappingProxyType({}))

    def __post_init__(self) -> None:
        if self.multiple < 1:
            raise ModelError(f"rotor harmonic multiple must be >= 1, got {self.multiple!r}")


class RotorVibration(msgspec.Struct, frozen=True):
    """The rotor (blades, speed in rad/s) and the harmonics it puts on the AHRS."""

    blades: int
    rotor_speed_rad_s: float
    harmonics: tuple[RotorHarmonic, ...]

    def __post_init__(self) -> None:
        if self.blades < 1 or not self.rotor_speed_rad_s > 0.0:
            raise ModelError("a rotor needs at least one blade and a positive speed")

    @property
    def blade_passage_rad_s(self) -> float:
        """``N_b Omega``, rad/s."""
        return self.blades * self.rotor_speed_rad_s

    def frequencies_hz(self) -> tuple[float, ...]:
        """Each harmonic's frequency, Hz, in order."""
        base = self.blade_passage_rad_s / (2.0 * math.pi)
        return tuple(h.multiple * base for h in self.harmonics)

    def for_lane(self, lane: str) -> LaneRotorVibration:
        """The vibration one lane reads (its scale and phase applied once, here)."""
        terms = []
        for h in self.harmonics:
            shift = h.lanes.get(lane, LaneShift())
            amplitudes = tuple(shift.scale * a for a in (*h.rate_rad_s, *h.attitude_rad))
            terms.append(
                (h.multiple * self.blade_passage_rad_s, h.phase_rad + shift.phase_rad, amplitudes)
            )
        return LaneRotorVibration(tuple(terms))


class LaneRotorVibration(msgspec.Struct, frozen=True):
    """One lane's harmonics: ``(omega rad/s, phase rad, (p, q, r, phi, theta) amplitudes)``."""

    terms: tuple[tuple[float, float, tuple[float, ...]], ...]

    def offsets(self, t_s: float) -> tuple[float, float, float, float, float]:
        """What the vibration adds at ``t_s`` to ``p, q, r`` (rad/s) and ``phi, theta`` (rad)."""
        p = q = r = phi = theta = 0.0
        for omega, phase, (ap, aq, ar, aphi, atheta) in self.terms:
            s = math.sin(omega * t_s + phase)
            p += ap * s
            q += aq * s
            r += ar * s
            phi += aphi * s
            theta += atheta * s
        return p, q, r, phi, theta
