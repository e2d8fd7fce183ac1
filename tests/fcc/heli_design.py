"""The hover SAS's design model, independent of the bench: the Lynx matrices, the PCUs and the
SAS gains as a linear closed loop, its eigenvalues, and its response to the scenario's
doublet simulated here (plant exact over 1 ms, SAS sampled at 200 Hz, demand applied 4 ms
after the sample as the bench's FCC frame does), fitted the way the verdict fits the run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import expm

from bench.fcc.heli_config import HeliSasConfig
from bench.runner.damping import ModeEstimate, measure_mode
from plant.aircraft import Aircraft

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class DesignModel:
    """States plant (8), PCUs (3), pitch stick lag (1). Open loop
    ``x' = open_a x + pcu_in demand + stick_b delta_eta``, SAS ``demand = delta - k x``;
    closed loop ``x' = a x + b delta_eta``."""

    open_a: FloatArray
    pcu_in: FloatArray
    stick_b: FloatArray
    k: FloatArray

    @property
    def a(self) -> FloatArray:
        closed: FloatArray = self.open_a - self.pcu_in @ self.k
        return closed


def design_model(aircraft: Aircraft, sas: HeliSasConfig) -> DesignModel:
    """Linear SAS (inner slopes, rates, pitch stick cancellation; notches left out: below
    their centres they are unity) about the hover."""
    model = aircraft.state_space
    assert model is not None
    index = {name: i for i, name in enumerate(model.states)}
    tau = np.array([aircraft.actuators[c].tau_s for c in ("eta", "xi", "zeta")])
    n = 12
    open_a = np.zeros((n, n))
    open_a[:8, :8] = model.a
    open_a[:8, 8:11] = model.input_matrix_for_channels()[:, :3]  # the collective held at trim
    open_a[8:11, 8:11] = -np.diag(1.0 / tau)
    open_a[11, 11] = -1.0 / sas.pitch.stick_lag_s
    stick_b = np.zeros(n)
    stick_b[11] = sas.pitch.stick_gain / sas.pitch.stick_lag_s
    k = np.zeros((3, n))
    k[0, index["theta"]] = sas.pitch.attitude_gain
    k[0, index["q"]] = sas.pitch.rate_gain_s
    k[0, 11] = -sas.pitch.attitude_gain
    k[1, index["phi"]] = sas.roll.attitude_gain
    k[1, index["p"]] = sas.roll.rate_gain_s
    k[2, index["r"]] = sas.yaw.rate_gain_s
    pcu_in = np.zeros((n, 3))
    pcu_in[8:11, :] = np.diag(1.0 / tau)
    return DesignModel(open_a, pcu_in, stick_b, k)


def pitch_mode(design: DesignModel) -> complex:
    """The closed loop's pitch attitude oscillation: the complex pair with most pitch in it."""
    values, vectors = np.linalg.eig(design.a)
    left = np.linalg.inv(vectors)
    shares = np.abs(vectors * left.T)
    best = max(
        (i for i, ev in enumerate(values) if ev.imag > 1e-6),
        key=lambda i: (shares[0, i] + shares[3, i]) / shares[:, i].sum(),
    )
    return complex(values[best])


def simulated_doublet_fit(
    design: DesignModel,
    start_s: float,
    half_s: float,
    amplitude_rad: float,
    window: tuple[float, float],
    duration_s: float,
) -> ModeEstimate | None:
    """The design loop flown through the doublet, q fitted over ``window`` (100 Hz rows)."""
    dt, fcc_every, delay = 0.001, 5, 4
    n = design.open_a.shape[0]
    aug = np.zeros((n + 4, n + 4))
    aug[:n, :n] = design.open_a
    aug[:n, n : n + 3] = design.pcu_in
    aug[:n, n + 3] = design.stick_b
    step = expm(aug * dt)  # exact over dt with the demand and the stick held
    ad, bd = step[:n, :n], step[:n, n:]
    t = np.arange(round(duration_s / dt)) * dt
    x = np.zeros(n)
    demand = np.zeros(3)
    pending: list[tuple[int, FloatArray]] = []
    q = np.zeros(t.size)
    for k, tk in enumerate(t):
        pilot = doublet_input(tk, start_s, half_s, amplitude_rad)
        if k % fcc_every == 0:
            command = -(design.k @ x)
            command[0] += pilot
            pending.append((k + delay, command))
        while pending and pending[0][0] <= k:
            demand = pending.pop(0)[1]
        x = ad @ x + bd @ np.concatenate([demand, [pilot]])
        q[k] = x[3]
    rows = slice(None, None, 10)
    return measure_mode(t[rows], q[rows], window[0], window[1] - window[0])


def doublet_input(t_s: float, start_s: float, half_s: float, amplitude: float) -> float:
    """A doublet's input at ``t_s``: ``amplitude`` for ``half_s``, then its opposite."""
    if start_s <= t_s < start_s + half_s:
        return amplitude
    if start_s + half_s <= t_s < start_s + 2 * half_s:
        return -amplitude
    return 0.0


def zeta_of(eigenvalue: complex) -> float:
    return -eigenvalue.real / abs(eigenvalue)


def degrees(value: float) -> float:
    return math.degrees(value)


GRAVITY = 9.80665


def collective_design_model(aircraft: Aircraft, sas: HeliSasConfig) -> DesignModel:
    """The hover SAS of :func:`design_model` with the collective channel (its PCU) and the
    collective law: states plant (8), PCUs (4), pitch stick lag (1), normal-acceleration lag
    (1). ``nz - nz0`` is the specific force's first-order change, ``-w'/g`` plus the gravity
    component's ``-sin th0 cos ph0 theta' - cos th0 sin ph0 phi'`` (hover, ``U0 = 0``); without
    a collective law the lag state is fed but not fed back."""
    model = aircraft.state_space
    assert model is not None
    index = {name: i for i, name in enumerate(model.states)}
    channels = ("eta", "xi", "zeta", "collective")
    tau = np.array([aircraft.actuators[c].tau_s for c in channels])
    n = 14
    b = model.input_matrix_for_channels()
    open_a = np.zeros((n, n))
    open_a[:8, :8] = model.a
    open_a[:8, 8:12] = b
    open_a[8:12, 8:12] = -np.diag(1.0 / tau)
    open_a[12, 12] = -1.0 / sas.pitch.stick_lag_s
    th0, ph0 = aircraft.trim.theta0_rad, aircraft.trim.phi0_rad
    nz = np.zeros(n)  # nz - nz0 as a row over the states
    nz[:8] = -model.a[index["w"]] / GRAVITY
    nz[8:12] = -b[index["w"]] / GRAVITY
    nz[index["theta"]] -= math.sin(th0) * math.cos(ph0)
    nz[index["phi"]] -= math.cos(th0) * math.sin(ph0)
    law = sas.collective
    lag_s = 1.0 if law is None else law.lag_s
    open_a[13] = nz / lag_s
    open_a[13, 13] -= 1.0 / lag_s
    stick_b = np.zeros(n)
    stick_b[12] = sas.pitch.stick_gain / sas.pitch.stick_lag_s
    k = np.zeros((4, n))
    k[0, index["theta"]] = sas.pitch.attitude_gain
    k[0, index["q"]] = sas.pitch.rate_gain_s
    k[0, 12] = -sas.pitch.attitude_gain
    k[1, index["phi"]] = sas.roll.attitude_gain
    k[1, index["p"]] = sas.roll.rate_gain_s
    k[2, index["r"]] = sas.yaw.rate_gain_s
    if law is not None:
        k[3, 13] = law.nz_gain_rad_per_g
    pcu_in = np.zeros((n, 4))
    pcu_in[8:12, :] = np.diag(1.0 / tau)
    return DesignModel(open_a, pcu_in, stick_b, k)


def simulated_collective_doublet(
    design: DesignModel,
    w_index: int,
    doublet: tuple[float, float, float],
    duration_s: float,
) -> tuple[FloatArray, FloatArray]:
    """Times and heave velocity (state ``w_index``, 100 Hz rows) of the collective design
    loop flown through a collective doublet ``(start_s, half_s, amplitude_rad)`` as the bench
    flies it (plant exact over 1 ms, SAS sampled at 200 Hz, demand applied 4 ms after the
    sample)."""
    start_s, half_s, amplitude_rad = doublet
    dt, fcc_every, delay = 0.001, 5, 4
    n = design.open_a.shape[0]
    aug = np.zeros((n + 4, n + 4))
    aug[:n, :n] = design.open_a
    aug[:n, n:] = design.pcu_in
    step = expm(aug * dt)
    ad, bd = step[:n, :n], step[:n, n:]
    t = np.arange(round(duration_s / dt)) * dt
    x = np.zeros(n)
    demand = np.zeros(4)
    pending: list[tuple[int, FloatArray]] = []
    w = np.zeros(t.size)
    for k, tk in enumerate(t):
        pilot = doublet_input(tk, start_s, half_s, amplitude_rad)
        if k % fcc_every == 0:
            command = -(design.k @ x)
            command[3] += pilot
            pending.append((k + delay, command))
        while pending and pending[0][0] <= k:
            demand = pending.pop(0)[1]
        x = ad @ x + bd @ demand
        w[k] = x[w_index]
    rows = slice(9, None, 10)  # the row at t = 0.01, 0.02, ... as the recorder takes them
    return np.asarray(t[rows] + dt, dtype=np.float64), w[rows]
