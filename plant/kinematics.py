"""Attitude kinematics: body rates <-> Euler rates (seed 3.16-3.18) and quaternions.

Euler sequence yaw psi, pitch theta, bank phi. Quaternions are ``(w, x, y, z)``, unit,
body-to-earth (they rotate body-axis vectors into earth axes).
"""

from __future__ import annotations

import math

from plant.errors import ModelError
from plant.state import GRAVITY_M_S2

Quaternion = tuple[float, float, float, float]

_GIMBAL_COS = 1e-9


def body_rates_from_euler_rates(
    phi: float, theta: float, phi_dot: float, theta_dot: float, psi_dot: float
) -> tuple[float, float, float]:
    """``p = phi' - psi' sin(theta)``, ``q = theta' cos(phi) + psi' cos(theta) sin(phi)``,
    ``r = psi' cos(theta) cos(phi) - theta' sin(phi)``."""
    sp, cp = math.sin(phi), math.cos(phi)
    st, ct = math.sin(theta), math.cos(theta)
    return (
        phi_dot - psi_dot * st,
        theta_dot * cp + psi_dot * ct * sp,
        psi_dot * ct * cp - theta_dot * sp,
    )


def euler_rates_from_body_rates(
    phi: float, theta: float, p: float, q: float, r: float
) -> tuple[float, float, float]:
    """The inverse of :func:`body_rates_from_euler_rates`; singular at ``theta = +-90 deg``."""
    sp, cp = math.sin(phi), math.cos(phi)
    ct = math.cos(theta)
    if abs(ct) < _GIMBAL_COS:
        raise ModelError("Euler rates are undefined at theta = +-90 deg (use quaternions)")
    psi_dot = (q * sp + r * cp) / ct
    return (p + psi_dot * math.sin(theta), q * cp - r * sp, psi_dot)


def quaternion_from_euler(phi: float, theta: float, psi: float) -> Quaternion:
    """Unit quaternion of the yaw-pitch-roll sequence."""
    cr, sr = math.cos(phi / 2.0), math.sin(phi / 2.0)
    cp, sp = math.cos(theta / 2.0), math.sin(theta / 2.0)
    cy, sy = math.cos(psi / 2.0), math.sin(psi / 2.0)
    return (
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    )


def euler_from_quaternion(q: Quaternion) -> tuple[float, float, float]:
    """``(phi, theta, psi)`` of a unit quaternion (theta clamped to +-90 deg)."""
    w, x, y, z = q
    phi = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    theta = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    psi = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return phi, theta, psi


def quaternion_multiply(a: Quaternion, b: Quaternion) -> Quaternion:
    """Hamilton product ``a b``."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    )


def quaternion_normalise(q: Quaternion) -> Quaternion:
    norm = math.sqrt(sum(c * c for c in q))
    if norm == 0.0:
        raise ModelError("cannot normalise a zero quaternion")
    w, x, y, z = (c / norm for c in q)
    return (w, x, y, z)


def integrate_quaternion(q: Quaternion, p: float, qr: float, r: float, dt_s: float) -> Quaternion:
    """Advance the attitude by body rates ``(p, qr, r)`` held constant over ``dt_s``.

    Exact for a constant rate: the body turns by ``|omega| dt`` about the fixed body axis
    ``omega/|omega|``, so ``q(t+dt) = q(t) (cos(a/2), sin(a/2) n)``.
    """
    rate = math.sqrt(p * p + qr * qr + r * r)
    half = 0.5 * rate * dt_s
    if rate * dt_s < 1e-12:
        delta: Quaternion = (1.0, 0.5 * p * dt_s, 0.5 * qr * dt_s, 0.5 * r * dt_s)
    else:
        k = math.sin(half) / rate
        delta = (math.cos(half), p * k, qr * k, r * k)
    return quaternion_normalise(quaternion_multiply(q, delta))


def rotate_body_to_earth(
    q: Quaternion, v: tuple[float, float, float]
) -> tuple[float, float, float]:
    """A body-axis vector expressed in earth axes."""
    _, x, y, z = quaternion_multiply(quaternion_multiply(q, (0.0, *v)), (q[0], -q[1], -q[2], -q[3]))
    return (x, y, z)


def specific_force(
    rates_of_change: tuple[float, float, float],
    trim_u_w: tuple[float, float],
    body_rates: tuple[float, float, float],
    theta: float,
    phi: float,
) -> tuple[float, float, float]:
    """What a body-mounted accelerometer reads (m/s^2, body axes) in the small-perturbation
    model: the rates of change of the perturbation velocities ``(du, dv, dw)`` about the
    trim velocities ``(u0, w0)``, the transport terms of the body rates ``(p, q, r)``, less
    gravity at attitude ``theta``, ``phi`` (``plant/PHYSICS.md``, the specific force)."""
    du, dv, dw = rates_of_change
    u0, w0 = trim_u_w
    p, q, r = body_rates
    g = GRAVITY_M_S2
    st, ct = math.sin(theta), math.cos(theta)
    sp, cp = math.sin(phi), math.cos(phi)
    return (du + w0 * q + g * st, dv + u0 * r - w0 * p - g * ct * sp, dw - u0 * q - g * ct * cp)
