"""Modes of a state-space model, each named by the states that take part in it.

Every eigenvalue of ``A`` is listed (a complex pair once, as one mode). How much each state
takes part in a mode is its participation factor ``|v_k w_k|`` (``v`` the right and ``w``
the left eigenvector, ``w = V^-1`` row), which does not depend on the states' units, so a
model mixing rad/s and m/s is judged fairly. States are gathered into motions (pitch:
theta, q; roll: phi, p; yaw: r, psi; surge: u; sway: v; heave: w); a mode is named by
the motions holding at least ``_SHARE`` of it, largest first, and by its kind: an
oscillation (complex pair), a subsidence (real, decaying), a divergence (real, growing)
or an integrator (zero).
"""

from __future__ import annotations

import msgspec
import numpy as np

from plant.modes import Mode, make_mode
from plant.state_space_model import StateSpaceModel

MOTIONS = (
    ("pitch", ("theta", "q")),
    ("roll", ("phi", "p")),
    ("yaw", ("r", "psi")),
    ("surge", ("u",)),
    ("sway", ("v",)),
    ("heave", ("w",)),
)
"""Motions a mode's name is made of, and the states each gathers."""

_SHARE = 0.2
_ZERO = 1e-9


class NamedMode(msgspec.Struct, frozen=True):
    """A mode with the participation (0-1, summing to 1) of each motion in it."""

    mode: Mode
    participation: dict[str, float]


def _kind(eigenvalue: complex) -> str:
    if abs(eigenvalue) <= _ZERO:
        return "integrator"
    if abs(eigenvalue.imag) > _ZERO:
        return "oscillation"
    return "divergence" if eigenvalue.real > 0.0 else "subsidence"


def state_space_modes(model: StateSpaceModel) -> list[NamedMode]:
    """Every mode of ``model``, fastest-decaying first (by real part, most negative first)."""
    eigenvalues, right = np.linalg.eig(model.a)
    left = np.linalg.inv(right)
    shares = np.abs(right * left.T)
    motion_of = {state: motion for motion, states in MOTIONS for state in states}
    modes: list[NamedMode] = []
    for index, eigenvalue in enumerate(eigenvalues):
        ev = complex(eigenvalue)
        if ev.imag < -_ZERO:
            continue  # the conjugate of a pair listed with its positive frequency
        column = shares[:, index] / shares[:, index].sum()
        participation = {motion: 0.0 for motion, _ in MOTIONS}
        for state, share in zip(model.states, column, strict=True):
            participation[motion_of[state]] += float(share)
        named = [m for m, share in sorted(participation.items(), key=lambda kv: -kv[1])]
        main = [m for m in named if participation[m] >= _SHARE] or named[:1]
        pair = [ev, ev.conjugate()] if ev.imag > _ZERO else [ev]
        name = f"{'-'.join(main)} {_kind(ev)}"
        modes.append(NamedMode(make_mode(name, pair), participation))
    return sorted(modes, key=lambda m: (m.mode.eigenvalues[0].real, m.mode.name))
