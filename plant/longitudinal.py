"""Longitudinal small-perturbation model: 4 states ``[u, w, q, theta]``, input ``[eta]``.

The equations (PHYSICS.md 3.34-3.36, generalised to a trim attitude ``theta0``) are written
as ``E x' = A' x + B' eta``. ``Zwdot`` and ``Mwdot`` put ``w'`` on the left: the mass matrix
``E`` carries them and ``A = E^-1 A'``, ``B = E^-1 B'``. With ``Zq = Zwdot = Mwdot = 0``,
``Mu = 0`` and ``theta0 = 0`` this is exactly the seed's (3.42).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from plant.aircraft import LongitudinalDerivatives, MassProperties, Trim
from plant.errors import ModelError
from plant.state import GRAVITY_M_S2

if TYPE_CHECKING:
    import control

STATES = ("u", "w", "q", "theta")


def longitudinal_matrices(
    mass: MassProperties,
    trim: Trim,
    d: LongitudinalDerivatives,
    g_m_s2: float = GRAVITY_M_S2,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """``(E, A', B', A)`` of ``E x' = A' x + B' eta`` with ``A = E^-1 A'``.

    Rows: X force, Z force, pitching moment, ``theta' = q``.
    """
    m, iy, u0, w0 = mass.m_kg, mass.Iy_kgm2, trim.U0_m_s, trim.W0_m_s
    c0, s0 = math.cos(trim.theta0_rad), math.sin(trim.theta0_rad)
    e = np.array(
        [
            [m, 0.0, 0.0, 0.0],
            [0.0, m - d.Zwdot, 0.0, 0.0],
            [0.0, -d.Mwdot, iy, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )
    a_prime = np.array(
        [
            [d.Xu, d.Xw, -m * w0, -m * g_m_s2 * c0],
            [d.Zu, d.Zw, d.Zq + m * u0, -m * g_m_s2 * s0],
            [d.Mu, d.Mw, d.Mq, 0.0],
            [0.0, 0.0, 1.0, 0.0],
        ]
    )
    b_prime = np.array([[0.0], [d.Zeta], [d.Meta], [0.0]])
    if abs(np.linalg.det(e)) < 1e-12 * m * m * iy:
        raise ModelError("longitudinal mass matrix is singular (m - Zwdot = 0?)")
    a = np.linalg.solve(e, a_prime)
    return e, a_prime, b_prime, a


def longitudinal_a_b(
    mass: MassProperties,
    trim: Trim,
    d: LongitudinalDerivatives,
    g_m_s2: float = GRAVITY_M_S2,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``(A, B)`` of ``x' = A x + B eta``, ``x = [u, w, q, theta]``, in numpy alone."""
    e, _, b_prime, a = longitudinal_matrices(mass, trim, d, g_m_s2)
    return a, np.asarray(np.linalg.solve(e, b_prime), dtype=np.float64)


def longitudinal_state_space(
    mass: MassProperties,
    trim: Trim,
    d: LongitudinalDerivatives,
    g_m_s2: float = GRAVITY_M_S2,
) -> control.StateSpace:
    """``x' = A x + B eta`` with ``x = [u, w, q, theta]`` (m/s, m/s, rad/s, rad), outputs = x."""
    import control

    a, b = longitudinal_a_b(mass, trim, d, g_m_s2)
    return control.ss(a, b, np.eye(4), np.zeros((4, 1)))
