"""Lateral small-perturbation model (PHYSICS.md 3.37-3.39, seed (3.43)) and its approximations.

States ``[v, p, r, phi]`` (optionally ``psi`` appended), inputs ``[xi, zeta]`` (aileron,
rudder). Convention: ``v`` positive to starboard (``beta = v / U0``), so a positive ``Nv``
yaws the nose into the relative wind: weathercock-stable. (The seed writes ``v = V psi`` for
the pure-yaw case; with the nose yawed right by ``psi`` on an unchanged path the body sees
``v = -U0 psi``, which is where the sign is absorbed.) A trim attitude ``theta0`` adds
``g cos(theta0)`` on the gravity term and ``phi' = p + r tan(theta0)``.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import msgspec
import numpy as np
from numpy.typing import NDArray

from plant.aircraft import LateralDerivatives, MassProperties, Trim
from plant.state import GRAVITY_M_S2

if TYPE_CHECKING:
    import control

STATES = ("v", "p", "r", "phi")
INPUTS = ("xi", "zeta")


def lateral_a_b(
    mass: MassProperties,
    trim: Trim,
    d: LateralDerivatives,
    *,
    with_heading: bool = False,
    g_m_s2: float = GRAVITY_M_S2,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``(A, B)`` of ``x' = A x + B [xi, zeta]``, ``x = [v, p, r, phi]`` (+ ``psi`` if
    ``with_heading``), in numpy alone."""
    m, ix, iz = mass.m_kg, mass.Ix_kgm2, mass.Iz_kgm2
    u0, w0, th0 = trim.U0_m_s, trim.W0_m_s, trim.theta0_rad
    a = np.array(
        [
            [d.Yv / m, w0, -u0, g_m_s2 * math.cos(th0)],
            [d.Lv / ix, d.Lp / ix, d.Lr / ix, 0.0],
            [d.Nv / iz, d.Np / iz, d.Nr / iz, 0.0],
            [0.0, 1.0, math.tan(th0), 0.0],
        ]
    )
    b = np.array(
        [
            [0.0, d.Yzeta / m],
            [d.Lxi / ix, d.Lzeta / ix],
            [d.Nxi / iz, d.Nzeta / iz],
            [0.0, 0.0],
        ]
    )
    if with_heading:
        a = np.block(
            [[a, np.zeros((4, 1))], [np.array([[0.0, 0.0, 1.0 / math.cos(th0), 0.0]]), 0.0]]
        )
        b = np.vstack([b, np.zeros((1, 2))])
    return a, b


def lateral_state_space(
    mass: MassProperties,
    trim: Trim,
    d: LateralDerivatives,
    *,
    with_heading: bool = False,
    g_m_s2: float = GRAVITY_M_S2,
) -> control.StateSpace:
    """``x' = A x + B [xi, zeta]``, ``x = [v, p, r, phi]`` (+ ``psi`` if ``with_heading``)."""
    import control

    a, b = lateral_a_b(mass, trim, d, with_heading=with_heading, g_m_s2=g_m_s2)
    n = a.shape[0]
    return control.ss(a, b, np.eye(n), np.zeros((n, 2)))


class PureRoll(msgspec.Struct, frozen=True):
    """Roll about x alone (PHYSICS.md section 6): ``p/xi = (Lxi/-Lp) / (1 + T_R s)``."""

    T_R_s: float
    p_ss_per_xi: float

    def p_step(self, t_s: float, xi_rad: float) -> float:
        """Roll rate at ``t_s`` after an aileron step of ``xi_rad`` from rest."""
        return self.p_ss_per_xi * xi_rad * (1.0 - math.exp(-t_s / self.T_R_s))

    def transfer_function(self) -> control.TransferFunction:
        import control

        return control.tf([self.p_ss_per_xi], [self.T_R_s, 1.0])


def pure_roll(mass: MassProperties, d: LateralDerivatives) -> PureRoll:
    """``T_R = Ix / -Lp`` (``Lp`` negative: damped)."""
    return PureRoll(T_R_s=mass.Ix_kgm2 / -d.Lp, p_ss_per_xi=d.Lxi / -d.Lp)


class PureYaw(msgspec.Struct, frozen=True):
    """Yaw about z alone: ``Iz psi'' - Nr psi' + Nv U0 psi = 0`` (v = -U0 psi)."""

    wn_rad_s: float
    zeta: float

    @property
    def period_s(self) -> float:
        """Damped period ``2 pi / (wn sqrt(1 - zeta^2))`` (inf when not oscillatory)."""
        if not self.zeta < 1.0:
            return math.inf
        return 2.0 * math.pi / (self.wn_rad_s * math.sqrt(1.0 - self.zeta**2))


def pure_yaw(mass: MassProperties, trim: Trim, d: LateralDerivatives) -> PureYaw:
    """``wn = sqrt(Nv U0 / Iz)``, ``zeta = -Nr / (2 sqrt(Nv U0 Iz))``; NaN if ``Nv <= 0``."""
    stiffness = d.Nv * trim.U0_m_s
    if stiffness <= 0.0:
        return PureYaw(wn_rad_s=math.nan, zeta=math.nan)
    wn = math.sqrt(stiffness / mass.Iz_kgm2)
    return PureYaw(wn_rad_s=wn, zeta=-d.Nr / (2.0 * math.sqrt(stiffness * mass.Iz_kgm2)))
