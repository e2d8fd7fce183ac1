"""The plant of a state-space aircraft: its matrices stepped exactly behind the same interface
as the fixed-wing ``AircraftPlant`` (reset, advance, step, state, x, state_names).

The bench's channels ``[eta, xi, zeta]`` (and ``collective`` where the file maps it) drive
the inputs the file maps them to; the other inputs stay at trim. When the model has no
heading state, ``psi`` is appended, integrated from the linearised Euler kinematics about
the trim attitude, ``psi' = (sin phi0 q + cos phi0 r) / cos theta0``, so that the AHRS's
heading follows a yawing model.

Derived outputs, to first order in the perturbations (as for the fixed-wing plant):
``theta = theta0 + theta'``, ``phi = phi0 + phi'`` and the specific force
``f = a - g_b`` with ``a`` from the seed's (3.13-3.15) about a trim with forward speed
``U0`` and ``W0`` (``V0 = 0``): ``ax = u' + W0 q + g sin th``,
``ay = v' + U0 r - W0 p - g cos th sin phi``, ``az = w' - U0 q - g cos th cos phi``. In
hover (``U0 = 0``) incidence and sideslip are undefined and read 0.
"""

from __future__ import annotations

import math

import numpy as np

from plant.aircraft import Aircraft
from plant.aircraft_plant import AircraftPlant, FloatArray
from plant.errors import ModelError
from plant.kinematics import specific_force
from plant.state import GRAVITY_M_S2, AircraftState, Surfaces

_OUTPUT_STATES = ("u", "v", "w", "p", "q", "r", "phi", "theta", "psi")


def state_space_a_b(aircraft: Aircraft) -> tuple[FloatArray, FloatArray, tuple[str, ...]]:
    """The plant's continuous ``(A, B)`` (inputs ``[eta, xi, zeta]``, then ``collective`` if
    mapped) and its state names, with ``psi`` appended when the model has none."""
    model = aircraft.state_space
    if model is None:
        raise ModelError(f"{aircraft.name}: not a state-space model")
    a, b, names = model.a.copy(), model.input_matrix_for_channels(), model.states
    if "psi" in names:
        return a, b, names
    n = a.shape[0]
    a_aug = np.zeros((n + 1, n + 1))
    a_aug[:n, :n] = a
    th0, ph0 = aircraft.trim.theta0_rad, aircraft.trim.phi0_rad
    if "q" in names:
        a_aug[n, names.index("q")] = math.sin(ph0) / math.cos(th0)
    if "r" in names:
        a_aug[n, names.index("r")] = math.cos(ph0) / math.cos(th0)
    return a_aug, np.vstack([b, np.zeros((1, b.shape[1]))]), (*names, "psi")


class StateSpacePlant(AircraftPlant):
    """Steps a state-space aircraft with the channels' positions held over each step (ZOH)."""

    def _continuous_model(
        self, aircraft: Aircraft
    ) -> tuple[FloatArray, FloatArray, tuple[str, ...]]:
        a, b, names = state_space_a_b(aircraft)
        self._index = tuple(names.index(name) if name in names else -1 for name in _OUTPUT_STATES)
        trim = aircraft.trim
        self._trim = (trim.U0_m_s, trim.W0_m_s, trim.theta0_rad, trim.phi0_rad)
        return a, b, names

    def _derive(self, surfaces: Surfaces, xs: list[float], xds: list[float]) -> AircraftState:
        index = self._index
        values = [xs[i] if i >= 0 else 0.0 for i in index]
        rates = [xds[i] if i >= 0 else 0.0 for i in index[:3]]
        u, v, w, p, q, r, phi_p, theta_p, psi = values
        du, dv, dw = rates
        u0, w0, th0, ph0 = self._trim
        g = GRAVITY_M_S2
        theta, phi = th0 + theta_p, ph0 + phi_p
        ax, ay, az = specific_force((du, dv, dw), (u0, w0), (p, q, r), theta, phi)
        forward = u0 > 0.0
        return AircraftState(
            t_s=self._t_s,
            u=u,
            w=w,
            q=q,
            theta=theta,
            v=v,
            p=p,
            r=r,
            phi=phi,
            psi=psi,
            alpha=math.atan2(w0, u0) + w / u0 if forward else 0.0,
            beta=v / u0 if forward else 0.0,
            ax=ax,
            ay=ay,
            az=az,
            nz_g=-az / g,
            surfaces=surfaces,
        )


def plant_for(aircraft: Aircraft, dt_s: float) -> AircraftPlant:
    """The plant that steps ``aircraft``: its matrices if it has them, else its derivatives."""
    if aircraft.state_space is not None:
        return StateSpacePlant(aircraft, dt_s)
    return AircraftPlant(aircraft, dt_s)
