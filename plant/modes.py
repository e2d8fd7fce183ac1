"""Modal analysis: name the aircraft's modes from the eigenvalues of its linear models.

Longitudinal: the two roots of largest magnitude are the short period, the two smallest the
phugoid (the two are well separated in any conventional aircraft). Lateral: a complex pair is
the Dutch roll; of the real roots the fastest is roll subsidence and the slowest the spiral.
With no complex pair, the middle two roots stand for the Dutch roll. Zero roots (pure
integrators such as theta in the constant-speed book model) are not modes and are skipped.
"""

from __future__ import annotations

import math

import msgspec
import numpy as np

from plant.aircraft import Aircraft
from plant.lateral import lateral_a_b
from plant.longitudinal import longitudinal_a_b
from plant.short_period import book_a_b

_ZERO = 1e-9


class Mode(msgspec.Struct, frozen=True):
    """One mode: its eigenvalues and the figures an engineer reads off them.

    ``wn_rad_s``/``zeta`` belong to second-order modes (None for first-order ones and for a
    real pair with roots of opposite sign). ``period_s`` is the damped period of an
    oscillation. ``time_constant_s = -1/Re(lambda)`` of the slower root: positive when it
    decays, negative when it diverges (the seed's sign for the spiral). ``time_to_double_s``
    is set for divergent modes, ``time_to_half_s`` for decaying ones.
    """

    name: str
    eigenvalues: tuple[complex, ...]
    wn_rad_s: float | None
    zeta: float | None
    period_s: float | None
    time_constant_s: float | None
    time_to_half_s: float | None
    time_to_double_s: float | None

    @property
    def stable(self) -> bool:
        return all(ev.real < 0.0 for ev in self.eigenvalues)


def make_mode(name: str, eigenvalues: list[complex]) -> Mode:
    """Figures of one mode from its one or two eigenvalues."""
    evs = tuple(sorted(eigenvalues, key=lambda ev: (ev.real, ev.imag)))
    wn = zeta = period = None
    if len(evs) == 2:
        product = (evs[0] * evs[1]).real
        if product > 0.0:
            wn = math.sqrt(product)
            zeta = -(evs[0] + evs[1]).real / (2.0 * wn)
        damped = abs(evs[0].imag)
        if damped > _ZERO:
            period = 2.0 * math.pi / damped
    slowest = max(evs, key=lambda ev: ev.real)
    sigma = slowest.real
    time_constant = None if abs(sigma) < _ZERO else -1.0 / sigma
    half = math.log(2.0) / -sigma if sigma < -_ZERO else None
    double = math.log(2.0) / sigma if sigma > _ZERO else None
    return Mode(name, evs, wn, zeta, period, time_constant, half, double)


def _pairs_first(eigenvalues: np.ndarray) -> list[complex]:
    return [complex(ev) for ev in eigenvalues if abs(ev) > _ZERO]


def longitudinal_modes(aircraft: Aircraft) -> list[Mode]:
    """Short period (and phugoid when the model has speed as a state)."""
    if aircraft.longitudinal is None:
        assert aircraft.short_period is not None
        a, _ = book_a_b(aircraft.short_period)
        return [make_mode("short_period", _pairs_first(np.linalg.eigvals(a)))]
    a, _ = longitudinal_a_b(aircraft.require_mass(), aircraft.trim, aircraft.longitudinal)
    return longitudinal_modes_of(a)


def longitudinal_modes_of(a: np.ndarray) -> list[Mode]:
    """Short period and phugoid of a 4-state ``[u w q theta]`` system matrix."""
    evs = sorted(_pairs_first(np.linalg.eigvals(a)), key=abs)
    modes = [make_mode("short_period", evs[-2:])]
    if len(evs) >= 4:
        modes.append(make_mode("phugoid", evs[:2]))
    return modes


def lateral_modes(aircraft: Aircraft) -> list[Mode]:
    """Roll subsidence, Dutch roll and spiral from the 4-state lateral model."""
    a, _ = lateral_a_b(aircraft.require_mass(), aircraft.trim, aircraft.lateral)
    return lateral_modes_of(a)


def lateral_modes_of(a: np.ndarray) -> list[Mode]:
    """Roll subsidence, Dutch roll and spiral of a 4-state ``[v p r phi]`` system matrix."""
    evs = _pairs_first(np.linalg.eigvals(a))
    complex_evs = [ev for ev in evs if abs(ev.imag) > _ZERO]
    real_evs = sorted((ev for ev in evs if abs(ev.imag) <= _ZERO), key=abs)
    modes: list[Mode] = []
    if len(complex_evs) == 2 and len(real_evs) == 2:
        modes.append(make_mode("roll_subsidence", [real_evs[1]]))
        modes.append(make_mode("dutch_roll", complex_evs))
        modes.append(make_mode("spiral", [real_evs[0]]))
        return modes
    ordered = sorted(evs, key=abs)
    if len(ordered) == 4:
        modes.append(make_mode("roll_subsidence", [ordered[3]]))
        modes.append(make_mode("dutch_roll", ordered[1:3]))
        modes.append(make_mode("spiral", [ordered[0]]))
    return modes


def aircraft_modes(aircraft: Aircraft) -> list[Mode]:
    """All modes, longitudinal first, in the order short period, phugoid, roll, Dutch, spiral."""
    return longitudinal_modes(aircraft) + lateral_modes(aircraft)
