"""Wire-neutral value types shared by the plant, the links and the bench.

Everything is SI (m, s, rad, m/s^2) in body axes: x forward, y right wing, z down.
Sign conventions for the control surfaces (the bench's own, chosen so that a positive
deflection produces a positive body moment and the seed's transfer functions keep their
printed signs):

* ``eta`` (tailplane/elevator): positive nose-up, so ``M_eta > 0``.
* ``xi`` (aileron): positive rolls right wing down, so ``L_xi > 0``.
* ``zeta`` (rudder): positive yaws nose right, so ``N_zeta > 0``.
* ``collective`` (a helicopter's main-rotor collective pitch): positive raises the blade
  angle, so the rotor thrust grows and the aircraft climbs (``Z_collective < 0``). Aircraft
  without one leave it at 0.
"""

from __future__ import annotations

import msgspec

GRAVITY_M_S2 = 9.80665
"""Standard gravity used for load factors and g units on the wire."""


class Surfaces(msgspec.Struct, frozen=True):
    """Control-surface positions (or commands) in radians; ``collective_rad`` only moves on
    an aircraft with a collective actuator."""

    eta_rad: float = 0.0
    xi_rad: float = 0.0
    zeta_rad: float = 0.0
    collective_rad: float = 0.0


class AircraftState(msgspec.Struct, frozen=True):
    """Plant truth at one instant: perturbations from trim plus derived quantities.

    ``u, w, v`` are velocity perturbations (m/s), ``p, q, r`` body rates (rad/s),
    ``phi, theta, psi`` Euler angles (rad, theta including the trim attitude),
    ``alpha, beta`` incidence and sideslip (rad, alpha including trim), ``ax, ay, az`` the
    specific force an accelerometer at the CG measures (m/s^2, body axes, ``az`` about ``-g``
    in level flight), ``nz_g`` the normal load factor (1.0 in level flight).
    """

    t_s: float
    u: float
    w: float
    q: float
    theta: float
    v: float
    p: float
    r: float
    phi: float
    psi: float
    alpha: float
    beta: float
    ax: float
    ay: float
    az: float
    nz_g: float
    surfaces: Surfaces


class AhrsSample(msgspec.Struct, frozen=True):
    """What one AHRS lane reports at one sample instant.

    ``seq`` counts the lane's samples from 0 and is what latency tracing follows through the
    links. ``t_s`` is the bench time at which the sample was taken (before any modelled
    latency). Rates in rad/s, specific force in m/s^2, angles in rad, ``quaternion`` is
    ``(w, x, y, z)`` body-to-earth, or ``None`` in a sample rebuilt from the bus by a
    receiver asked not to (the CAN frames carry the Euler angles only, and the FCC lanes fly
    on those: nine rebuilt quaternions per FCC frame that nothing read).
    """

    lane: str
    seq: int
    t_s: float
    p: float
    q: float
    r: float
    ax: float
    ay: float
    az: float
    phi: float
    theta: float
    psi: float
    beta: float
    quaternion: tuple[float, float, float, float] | None

    @property
    def nz_g(self) -> float:
        """Normal load factor in g (1.0 in level flight)."""
        return -self.az / GRAVITY_M_S2
