"""The truth-side plant: an aircraft's linear longitudinal and lateral models stepped exactly.

One block-diagonal continuous model, states ``[long..., v, p, r, phi, psi]`` and inputs
``[eta, xi, zeta]``. The longitudinal block is the 4-state ``[u, w, q, theta]`` model from
derivatives, or, for a ``[short_period]`` book aircraft, ``[alpha, q, theta]`` (constant
speed, ``theta' = q``). It is built in numpy and discretised (ZOH) once per ``dt``, kept in
the plant and in the disk cache (``plant.model_cache``: with it warm, python-control is not
imported at all); a step is numpy matrix products and a few ``math`` calls.

Derived outputs (``plant.state.AircraftState``), all to first order in the perturbations:

* ``alpha = alpha0 + w/U0`` with ``alpha0 = atan2(W0, U0)``; ``beta = v/U0``;
  ``theta = theta0 + theta_pert``.
* Specific force (what an accelerometer at the CG reads) is the inertial acceleration minus
  gravity in body axes, ``f = a - g_b`` with ``g_b = g (-sin th, cos th sin phi, cos th cos phi)``
  and ``a`` from the seed's (3.13-3.15) about trim:
  ``ax = u' + W0 q + g sin th``, ``ay = v' + U0 r - W0 p - g cos th sin phi``,
  ``az = w' - U0 q - g cos th cos phi``.
* ``nz_g = -az/g``: 1 in level flight and ``1 - (w' - U0 q)/g`` for small attitudes
  (a steady pull at ``q = g/U0`` reads 2 g).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from plant.aircraft import Aircraft
from plant.discrete import zoh_discretise
from plant.errors import ModelError
from plant.kinematics import specific_force
from plant.lateral import lateral_a_b
from plant.longitudinal import longitudinal_a_b
from plant.short_period import book_a_b
from plant.state import GRAVITY_M_S2, AircraftState, Surfaces

if TYPE_CHECKING:
    import control

FloatArray = NDArray[np.float64]


def combined_a_b(aircraft: Aircraft) -> tuple[FloatArray, FloatArray, tuple[str, ...]]:
    """The plant's continuous ``(A, B)`` and its state names, in numpy alone."""
    if aircraft.longitudinal is not None:
        a_long, b_long = longitudinal_a_b(
            aircraft.require_mass(), aircraft.trim, aircraft.longitudinal
        )
        long_names: tuple[str, ...] = ("u", "w", "q", "theta")
    elif aircraft.short_period is not None:
        a_book, b_book = book_a_b(aircraft.short_period)
        a_long = np.zeros((3, 3))
        a_long[:2, :2] = a_book
        a_long[2, 1] = 1.0
        b_long = np.vstack([b_book, np.zeros((1, 1))])
        long_names = ("alpha", "q", "theta")
    else:
        raise ModelError(f"{aircraft.name}: no longitudinal model")
    a_lat, b_lat = lateral_a_b(
        aircraft.require_mass(), aircraft.trim, aircraft.lateral, with_heading=True
    )
    nl, nt = a_long.shape[0], a_long.shape[0] + a_lat.shape[0]
    a = np.zeros((nt, nt))
    b = np.zeros((nt, 3))
    a[:nl, :nl] = a_long
    a[nl:, nl:] = a_lat
    b[:nl, 0:1] = b_long
    b[nl:, 1:3] = b_lat
    names = (*long_names, "v", "p", "r", "phi", "psi")
    return a, b, names


def combined_state_space(aircraft: Aircraft) -> tuple[control.StateSpace, tuple[str, ...]]:
    """The plant's continuous model and its state names, outputs = states."""
    import control

    a, b, names = combined_a_b(aircraft)
    nt = a.shape[0]
    return control.ss(a, b, np.eye(nt), np.zeros((nt, 3))), names


class AircraftPlant:
    """Steps one aircraft with the control surfaces held over each step (exact ZOH).

    ``surfaces`` are surface positions (after the actuators). ``reset(x0)`` takes perturbation
    states by name (see ``state_names``); missing ones are zero. ``advance`` steps without
    building the derived outputs, which ``state`` builds when it is next read: a caller that
    reads the state every few steps pays for it only then.
    """

    def __init__(self, aircraft: Aircraft, dt_s: float) -> None:
        self.aircraft = aircraft
        self.dt_s = dt_s
        self._a, self._b, self.state_names = self._continuous_model(aircraft)
        self._steppers: dict[float, FloatArray] = {}
        self._stepper(dt_s)
        self._book = aircraft.longitudinal is None
        self._nl = 3 if self._book else 4
        trim = aircraft.trim
        self._u0, self._w0, self._th0 = trim.U0_m_s, trim.W0_m_s, trim.theta0_rad
        self._alpha0 = math.atan2(trim.W0_m_s, trim.U0_m_s)
        self._collective = self._b.shape[1] == 4  # a fourth input: the collective channel
        n, m = self._b.shape
        self._xu: FloatArray = np.zeros(n + m)
        """``[x; u]``, the product's operand, kept in place: the state is its first ``n``."""
        self._x: FloatArray = self._xu[:n]  # a view: the state as the last step left it
        self._t0_s = 0.0
        self._ticks: dict[float, int] = {}
        self._t_s = 0.0
        self._state: AircraftState | None = self._derive_at_rest(Surfaces())
        self._last_step: tuple[Surfaces, FloatArray] | None = None

    def _continuous_model(
        self, aircraft: Aircraft
    ) -> tuple[FloatArray, FloatArray, tuple[str, ...]]:
        """``(A, B)`` with inputs ``[eta, xi, zeta]`` (``[eta, xi, zeta, collective]`` for a
        model with a collective channel) and the state names (a subclass's hook)."""
        return combined_a_b(aircraft)

    def _stepper(self, dt_s: float) -> FloatArray:
        """``[[Ad, Bd], [A Ad, A Bd + B]]`` for ``dt_s``: one product of it with ``[x; u]``
        gives the next state and its derivative (for the accelerations) at once."""
        step = self._steppers.get(dt_s)
        if step is None:
            a, b = self._a, self._b
            n, m = b.shape
            ad, bd, _, _ = zoh_discretise(a, b, np.eye(n), np.zeros((n, m)), dt_s)
            step = np.block([[ad, bd], [a @ ad, a @ bd + b]])
            self._steppers[dt_s] = step
        return step

    def reset(self, x0: Mapping[str, float] | None = None, t_s: float = 0.0) -> AircraftState:
        """Back to trim (plus the given perturbations) at time ``t_s``, surfaces at zero."""
        x = np.zeros(self._a.shape[0])
        for name, value in (x0 or {}).items():
            if name not in self.state_names:
                raise ModelError(f"unknown plant state {name!r}; states: {self.state_names}")
            x[self.state_names.index(name)] = float(value)
        self._x[:] = x
        self._t0_s = t_s
        self._ticks = {}
        self._t_s = t_s
        self._last_step = None
        state = self._state = self._derive_at_rest(Surfaces())
        return state

    def step(self, dt_s: float, surfaces: Surfaces) -> AircraftState:
        """Advance ``dt_s`` with ``surfaces`` held; return the state at the end of the step."""
        self.advance(dt_s, surfaces)
        return self.state

    def advance(self, dt_s: float, surfaces: Surfaces) -> None:
        """Advance ``dt_s`` with ``surfaces`` held, leaving ``state`` to be derived when read."""
        xu, n = self._xu, self._x.shape[0]
        xu[n] = surfaces.eta_rad
        xu[n + 1] = surfaces.xi_rad
        xu[n + 2] = surfaces.zeta_rad
        if self._collective:
            xu[n + 3] = surfaces.collective_rad
        out = self._stepper(dt_s) @ xu
        xu[:n] = out[:n]
        ticks = self._ticks.get(dt_s, 0) + 1
        self._ticks[dt_s] = ticks
        # time from step counts, not a running sum: step k of dt is exactly t0 + k dt
        if len(self._ticks) == 1:
            self._t_s = self._t0_s + ticks * dt_s
        else:
            self._t_s = self._t0_s + sum(count * dt for dt, count in self._ticks.items())
        self._last_step = (surfaces, out)
        self._state = None

    @property
    def state(self) -> AircraftState:
        """The state at the end of the last step (or of the reset)."""
        state = self._state
        if state is None:
            last = self._last_step
            assert last is not None  # only advance() clears the state, and it sets last
            surfaces, out = last
            n = self._x.shape[0]
            values: list[float] = out.tolist()
            state = self._state = self._derive(surfaces, values[:n], values[n:])
        return state

    @property
    def x(self) -> FloatArray:
        """The perturbation state vector (a copy), ordered as ``state_names``."""
        return self._x.copy()

    def _derive_at_rest(self, surfaces: Surfaces) -> AircraftState:
        """The state for the current ``x`` and ``surfaces`` (after a reset)."""
        inputs = [surfaces.eta_rad, surfaces.xi_rad, surfaces.zeta_rad, surfaces.collective_rad]
        u = np.array(inputs[: self._b.shape[1]])
        xd = self._a @ self._x + self._b @ u
        return self._derive(surfaces, self._x.tolist(), xd.tolist())

    def _derive(self, surfaces: Surfaces, xs: list[float], xds: list[float]) -> AircraftState:
        nl = self._nl
        u0, w0, g = self._u0, self._w0, GRAVITY_M_S2
        if self._book:
            alpha_p, q, theta_p = xs[0], xs[1], xs[2]
            du, dw = 0.0, u0 * xds[0]
            u_p, w_p = 0.0, u0 * alpha_p
        else:
            u_p, w_p, q, theta_p = xs[:4]
            du, dw = xds[0], xds[1]
            alpha_p = w_p / u0
        v, p, r, phi, psi = xs[nl:]
        dv = xds[nl]
        theta = self._th0 + theta_p
        ax, ay, az = specific_force((du, dv, dw), (u0, w0), (p, q, r), theta, phi)
        return AircraftState(
            t_s=self._t_s,
            u=u_p,
            w=w_p,
            q=q,
            theta=theta,
            v=v,
            p=p,
            r=r,
            phi=phi,
            psi=psi,
            alpha=self._alpha0 + alpha_p,
            beta=v / u0,
            ax=ax,
            ay=ay,
            az=az,
            nz_g=-az / g,
            surfaces=surfaces,
        )
