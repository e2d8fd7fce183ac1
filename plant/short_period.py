"""Short-period pitch dynamics: coefficients, 2-state models, transfer functions, rate damper.

The seed's form (PHYSICS.md section 4) is ``q/eta = K (1 + T2 s) / (s^2 + A1 s + A2)`` and
``alpha/eta = K T2 / (s^2 + A1 s + A2)``. Its Z_alpha, M_alpha, M_q are magnitudes of the
stabilising effects; from the signed body-axis derivatives of ``plant.aircraft`` that is
``Z_alpha = -U0 Zw``, ``M_alpha = -U0 Mw``, ``M_q = -Mq``, hence ``T1 = Iy / -Mq`` and
``T2 = m / -Zw``.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import msgspec
import numpy as np
from numpy.typing import NDArray

from plant.aircraft import Aircraft, LongitudinalDerivatives, MassProperties, ShortPeriodBook, Trim
from plant.errors import ModelError

if TYPE_CHECKING:
    import control


class ShortPeriodCoefficients(msgspec.Struct, frozen=True):
    """``K, T1, T2, A1, A2`` of the short-period pitch-rate response, with derived figures."""

    K: float
    T1_s: float
    T2_s: float
    A1: float
    A2: float

    @property
    def wn_rad_s(self) -> float:
        """Undamped natural frequency ``sqrt(A2)`` (NaN when A2 <= 0: divergent)."""
        return math.sqrt(self.A2) if self.A2 > 0.0 else math.nan

    @property
    def zeta(self) -> float:
        """Damping ratio ``A1 / (2 sqrt(A2))`` (NaN when A2 <= 0)."""
        return self.A1 / (2.0 * math.sqrt(self.A2)) if self.A2 > 0.0 else math.nan

    @property
    def q_ss_per_eta(self) -> float:
        """Steady pitch rate per unit tailplane ``K / A2`` ((rad/s)/rad)."""
        return self.K / self.A2

    @property
    def alpha_ss_per_eta(self) -> float:
        """Steady incidence per unit tailplane ``K T2 / A2`` (rad/rad)."""
        return self.K * self.T2_s / self.A2

    @property
    def stable(self) -> bool:
        """Both roots in the left half plane: ``A1 > 0`` and ``A2 > 0``."""
        return self.A1 > 0.0 and self.A2 > 0.0

    def book(self) -> ShortPeriodBook:
        """The same response in book form (``K, T2, A1, A2``)."""
        return ShortPeriodBook(K=self.K, T2_s=self.T2_s, A1=self.A1, A2=self.A2)


def coefficients_from_book(book: ShortPeriodBook) -> ShortPeriodCoefficients:
    """Coefficients of a stated transfer function; ``1/T1 = A1 - 1/T2`` (inf when zero)."""
    inv_t1 = book.A1 - 1.0 / book.T2_s
    t1 = math.inf if inv_t1 == 0.0 else 1.0 / inv_t1
    return ShortPeriodCoefficients(K=book.K, T1_s=t1, T2_s=book.T2_s, A1=book.A1, A2=book.A2)


def coefficients_from_derivatives(
    mass: MassProperties, trim: Trim, d: LongitudinalDerivatives
) -> ShortPeriodCoefficients:
    """Coefficients of q/eta of the exact 2-state model (:func:`derivative_state_space`).

    With ``Zq = Zwdot = Mwdot = Zeta = 0`` this is exactly PHYSICS.md section 4:
    ``T1 = Iy/-Mq``, ``T2 = m/-Zw``, ``K = Meta/(Iy T2)``, ``A1 = 1/T1 + 1/T2``,
    ``A2 = -U0 Mw/Iy + 1/(T1 T2)``. Otherwise ``A1, A2`` are the exact characteristic
    polynomial and ``K (1 + T2 s)`` the exact q/eta numerator.
    """
    a, b = _alpha_q_matrices(mass, trim, d)
    a1 = -float(np.trace(a))
    a2 = float(np.linalg.det(a))
    # q/eta numerator: b_q s + (a_qa b_a - a_aa b_q), from the adjugate of (sI - A).
    k = float(b[1])
    b0 = float(a[1, 0] * b[0] - a[0, 0] * b[1])
    if k == 0.0 or b0 == 0.0:
        raise ModelError("short-period q/eta has no (1 + T2 s) numerator: check Meta and Zw")
    t2 = k / b0
    inv_t1 = a1 - 1.0 / t2
    t1 = math.inf if inv_t1 == 0.0 else 1.0 / inv_t1
    return ShortPeriodCoefficients(K=k / t2, T1_s=t1, T2_s=t2, A1=a1, A2=a2)


def short_period_coefficients(aircraft: Aircraft) -> ShortPeriodCoefficients:
    """The aircraft's coefficients: its book form if it has one, else from its derivatives."""
    if aircraft.short_period is not None:
        return coefficients_from_book(aircraft.short_period)
    if aircraft.longitudinal is None:
        raise ModelError(f"{aircraft.name}: neither [short_period] nor [longitudinal]")
    return coefficients_from_derivatives(
        aircraft.require_mass(), aircraft.trim, aircraft.longitudinal
    )


def book_a_b(book: ShortPeriodBook) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``(A, B)`` of :func:`book_state_space`, in numpy alone.

    Realisation: ``alpha' = q - alpha/T2``, ``q' = -a alpha - q/T1 + K T2 eta`` with
    ``1/T1 = A1 - 1/T2`` and ``a = A2 - 1/(T1 T2)``, so that q/eta and alpha/eta are the
    book's transfer functions exactly.
    """
    inv_t2 = 1.0 / book.T2_s
    inv_t1 = book.A1 - inv_t2
    m_alpha = book.A2 - inv_t1 * inv_t2
    a = np.array([[-inv_t2, 1.0], [-m_alpha, -inv_t1]])
    b = np.array([[0.0], [book.K * book.T2_s]])
    return a, b


def book_state_space(book: ShortPeriodBook) -> control.StateSpace:
    """States and outputs ``[alpha, q]`` (rad, rad/s), input ``[eta]`` (rad), realising the
    book's q/eta and alpha/eta exactly (see :func:`book_a_b`)."""
    import control

    a, b = book_a_b(book)
    return control.ss(a, b, np.eye(2), np.zeros((2, 1)))


def _alpha_q_matrices(
    mass: MassProperties, trim: Trim, d: LongitudinalDerivatives
) -> tuple[np.ndarray, np.ndarray]:
    """``alpha' , q'`` rows at constant speed, ``alpha = w/U0``, mass matrix solved."""
    u0, m, iy = trim.U0_m_s, mass.m_kg, mass.Iy_kgm2
    # E [alpha', q']^T = A' [alpha, q]^T + B' eta
    e = np.array([[(m - d.Zwdot) * u0, 0.0], [-d.Mwdot * u0, iy]])
    a_prime = np.array([[d.Zw * u0, d.Zq + m * u0], [d.Mw * u0, d.Mq]])
    b_prime = np.array([d.Zeta, d.Meta])
    return np.linalg.solve(e, a_prime), np.linalg.solve(e, b_prime)


def derivative_state_space(
    mass: MassProperties, trim: Trim, d: LongitudinalDerivatives
) -> control.StateSpace:
    """The constant-speed 2-state model from derivatives: states/outputs ``[alpha, q]``."""
    import control

    a, b = _alpha_q_matrices(mass, trim, d)
    return control.ss(a, b.reshape(2, 1), np.eye(2), np.zeros((2, 1)))


def q_over_eta(book: ShortPeriodBook) -> control.TransferFunction:
    """``K (1 + T2 s) / (s^2 + A1 s + A2)``."""
    import control

    return control.tf([book.K * book.T2_s, book.K], [1.0, book.A1, book.A2])


def alpha_over_eta(book: ShortPeriodBook) -> control.TransferFunction:
    """``K T2 / (s^2 + A1 s + A2)``."""
    import control

    return control.tf([book.K * book.T2_s], [1.0, book.A1, book.A2])


class RateDamperDesign(msgspec.Struct, frozen=True):
    """A pitch-rate damper ``eta = delta - G_q q`` and what it gives (PHYSICS.md section 8)."""

    gearing: float
    """``G_q``: surface rad per rad/s (numerically the same as deg per deg/s)."""
    closed_loop: ShortPeriodBook
    """``q/delta = K (1 + T2 s) / (s^2 + (A1 + K T2 G_q) s + (A2 + K G_q))``."""
    loop_gain: float
    """``K G_q / A2``: the static loop gain of the rate loop."""

    @property
    def wn_rad_s(self) -> float:
        return math.sqrt(self.closed_loop.A2)

    @property
    def zeta(self) -> float:
        return self.closed_loop.A1 / (2.0 * math.sqrt(self.closed_loop.A2))


def rate_damper_gearing_for_damping(book: ShortPeriodBook, zeta: float) -> RateDamperDesign:
    """The gearing ``G_q >= 0`` that gives the closed loop damping ratio ``zeta``.

    From ``(A1 + K T2 G)^2 = 4 zeta^2 (A2 + K G)``: a quadratic in ``G``; the smallest
    non-negative root is taken.
    """
    if not zeta > 0.0:
        raise ModelError(f"damping ratio must be positive, got {zeta!r}")
    k, t2, a1, a2 = book.K, book.T2_s, book.A1, book.A2
    four_z2 = 4.0 * zeta * zeta
    roots = np.roots([(k * t2) ** 2, 2.0 * a1 * k * t2 - four_z2 * k, a1 * a1 - four_z2 * a2])
    real = sorted(float(r.real) for r in roots if abs(r.imag) < 1e-12 and r.real >= 0.0)
    if not real:
        raise ModelError(f"no non-negative rate gearing gives zeta = {zeta}")
    gearing = real[0]
    closed = ShortPeriodBook(K=k, T2_s=t2, A1=a1 + k * t2 * gearing, A2=a2 + k * gearing)
    return RateDamperDesign(gearing=gearing, closed_loop=closed, loop_gain=k * gearing / a2)


class AllMovingTailDerivation(msgspec.Struct, frozen=True):
    """The seed's section 3.5.5 derivation of the short-period derivatives from trim data."""

    Z_alpha: float
    """Lift per rad of incidence (magnitude, N/rad)."""
    M_eta: float
    """Pitching moment per rad of tailplane (N m/rad, nose-up positive)."""
    M_q: float
    """Pitch damping magnitude (N m s/rad)."""

    def signed(self, U0_m_s: float, M_alpha: float) -> dict[str, float]:
        """The signed body-axis derivatives ``Zw, Mw, Mq, Meta`` of a config file."""
        return {
            "Zw": -self.Z_alpha / U0_m_s,
            "Mw": -M_alpha / U0_m_s,
            "Mq": -self.M_q,
            "Meta": self.M_eta,
        }


def derive_all_moving_tail(
    m_kg: float,
    U0_m_s: float,
    M_alpha: float,
    tail_arm_m: float,
    alpha_per_g_rad: float,
    eta_per_g_rad: float,
    g_m_s2: float,
) -> AllMovingTailDerivation:
    """Short-period derivatives from the trim figures the seed gives (PHYSICS.md section 5).

    ``Z_alpha alpha_g = m g``; an all-moving tailplane's damping is ``M_q = (l_t/U) M_eta``;
    a steady 1 g pull (``q = g/U``) balances ``M_eta eta_g = M_alpha alpha_g + M_q q``.
    """
    z_alpha = m_kg * g_m_s2 / alpha_per_g_rad
    ratio = tail_arm_m / U0_m_s
    q_pull = g_m_s2 / U0_m_s
    m_eta = M_alpha * alpha_per_g_rad / (eta_per_g_rad - ratio * q_pull)
    return AllMovingTailDerivation(Z_alpha=z_alpha, M_eta=m_eta, M_q=ratio * m_eta)
