"""AHRS lane sensor model: plant truth -> one lane's ``AhrsSample``, with errors and faults.

Each lane has its own seeded ``numpy`` generator (repeatable for a seed), Gaussian noise per
signal class, a constant bias, a vibration harmonic on rates and accelerations, optionally
rotor harmonics on rates and attitudes (``plant.rotor_vibration``), a sample rate and a
latency. The attitude is integrated from the lane's own measured rates as a quaternion
(exact for rates held over a sample), aligned to the truth at the first sample, so rate
errors show up as attitude drift the way they do in a strap-down unit. Latency is a short
history buffer: a sample taken at ``t`` reports the measurement of ``t - latency``.

Faults (``SensorFault``) are injected by scenarios or MAVLink failure injection.
"""

from __future__ import annotations

import math
from collections import deque

import msgspec
import numpy as np

from plant.errors import ModelError
from plant.kinematics import (
    euler_from_quaternion,
    integrate_quaternion,
    quaternion_from_euler,
)
from plant.normal_draws import NormalDraws
from plant.rotor_vibration import RotorVibration
from plant.state import AhrsSample, AircraftState

SIGNALS = ("p", "q", "r", "ax", "ay", "az", "phi", "theta", "psi", "beta")
"""Signals a fault can target; ``"*"`` targets all of them."""

FAULT_KINDS = ("hardover", "stuck", "drift", "noise", "dropout", "delay", "intermittent")

_ANGLES = ("phi", "theta", "psi", "beta")


class AhrsLaneConfig(msgspec.Struct, frozen=True):
    """Error model of one lane (SI: rad, rad/s, m/s^2, s, Hz)."""

    rate_noise_rad_s: float = 0.001
    accel_noise_m_s2: float = 0.02
    angle_noise_rad: float = 0.0005
    rate_bias_rad_s: tuple[float, float, float] = (0.0, 0.0, 0.0)
    accel_bias_m_s2: tuple[float, float, float] = (0.0, 0.0, 0.0)
    vibration_rate_rad_s: float = 0.0
    vibration_accel_m_s2: float = 0.0
    vibration_hz: float = 0.0
    sample_rate_hz: float = 100.0
    latency_s: float = 0.0
    rotor: RotorVibration | None = None

    def __post_init__(self) -> None:
        if not self.sample_rate_hz > 0.0:
            raise ModelError(f"AHRS sample rate must be positive, got {self.sample_rate_hz!r}")
        if self.latency_s < 0.0:
            raise ModelError(f"AHRS latency must not be negative, got {self.latency_s!r}")


class SensorFault(msgspec.Struct, frozen=True):
    """One fault on one signal (or ``"*"``) from ``start_s`` for ``duration_s`` (None: latched).

    ``magnitude`` by kind: hardover -> the forced value; stuck -> unused (frozen at the last
    good value); drift -> added per second; noise -> extra sigma; dropout -> unused (no
    sample); delay -> extra latency in s; intermittent -> the on/off period in s (dropout for
    the first half of each period).
    """

    kind: str
    signal: str
    magnitude: float
    start_s: float
    duration_s: float | None = None

    def __post_init__(self) -> None:
        if self.kind not in FAULT_KINDS:
            raise ModelError(f"unknown fault kind {self.kind!r}; kinds: {FAULT_KINDS}")
        if self.signal != "*" and self.signal not in SIGNALS:
            raise ModelError(f"unknown AHRS signal {self.signal!r}; signals: {SIGNALS}")
        if self.kind in ("intermittent", "delay") and not self.magnitude > 0.0:
            raise ModelError(f"{self.kind} fault needs a positive magnitude")

    def active(self, t_s: float) -> bool:
        if t_s < self.start_s:
            return False
        return self.duration_s is None or t_s < self.start_s + self.duration_s

    def applies_to(self, signal: str) -> bool:
        return self.signal in ("*", signal)


class _Measurement(msgspec.Struct):
    t_s: float
    values: dict[str, float] = msgspec.field(default_factory=dict)
    quaternion: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)


class AhrsLane:
    """One AHRS lane. Call ``sample(truth)`` at the lane's sample instants."""

    def __init__(self, lane: str, config: AhrsLaneConfig, seed: int) -> None:
        self.lane = lane
        self.config = config
        self._normals = NormalDraws(np.random.default_rng(seed))
        self._faults: list[SensorFault] = []
        self._history: deque[_Measurement] = deque()
        self._quaternion: tuple[float, float, float, float] | None = None
        self._last_t: float | None = None
        self._last_reported: dict[str, float] = {}
        self._seq = 0
        self._rotor = None if config.rotor is None else config.rotor.for_lane(lane)

    @property
    def period_s(self) -> float:
        return 1.0 / self.config.sample_rate_hz

    def inject(self, fault: SensorFault) -> None:
        self._faults.append(fault)

    def clear_faults(self, signal: str | None = None) -> None:
        """Remove every fault, or only those targeting ``signal`` (``"*"`` faults included)."""
        if signal is None:
            self._faults.clear()
        else:
            self._faults = [f for f in self._faults if f.signal != signal]

    @property
    def faults(self) -> tuple[SensorFault, ...]:
        return tuple(self._faults)

    def _faulted(
        self, measured: dict[str, float], active: list[SensorFault], t: float
    ) -> dict[str, float] | None:
        """The measured values as the ``active`` faults make them (a copy), or None when one
        of them blanks the sample (dropout, the off half of an intermittent)."""
        if any(f.kind == "dropout" for f in active) or any(
            f.kind == "intermittent" and ((t - f.start_s) % f.magnitude) < 0.5 * f.magnitude
            for f in active
        ):
            return None
        values = dict(measured)
        for fault in active:
            for name in SIGNALS:
                if not fault.applies_to(name):
                    continue
                if fault.kind == "hardover":
                    values[name] = fault.magnitude
                elif fault.kind == "stuck":
                    values[name] = self._last_reported.get(name, values[name])
                elif fault.kind == "drift":
                    values[name] += fault.magnitude * (t - fault.start_s)
                elif fault.kind == "noise":
                    values[name] += fault.magnitude * self._normals.take(1)[0]
        return values

    def _measure(self, truth: AircraftState) -> _Measurement:
        cfg, t = self.config, truth.t_s
        vib = 0.0
        if cfg.vibration_hz > 0.0:
            vib = math.sin(2.0 * math.pi * cfg.vibration_hz * t)
        noise = self._normals.take(10)
        # written out signal by signal (the same sums in the same order as a loop over the
        # names would make): this runs for every lane at every AHRS sample
        rate_bias, rate_noise = cfg.rate_bias_rad_s, cfg.rate_noise_rad_s
        rate_vib = cfg.vibration_rate_rad_s * vib
        accel_bias, accel_noise = cfg.accel_bias_m_s2, cfg.accel_noise_m_s2
        accel_vib = cfg.vibration_accel_m_s2 * vib
        p = truth.p + rate_bias[0] + rate_noise * noise[0] + rate_vib
        q = truth.q + rate_bias[1] + rate_noise * noise[1] + rate_vib
        r = truth.r + rate_bias[2] + rate_noise * noise[2] + rate_vib
        rotor = self._rotor
        if rotor is not None:
            rotor_p, rotor_q, rotor_r, rotor_phi, rotor_theta = rotor.offsets(t)
            p, q, r = p + rotor_p, q + rotor_q, r + rotor_r
        if self._quaternion is None or self._last_t is None:
            self._quaternion = quaternion_from_euler(truth.phi, truth.theta, truth.psi)
        else:
            self._quaternion = integrate_quaternion(self._quaternion, p, q, r, t - self._last_t)
        self._last_t = t
        phi, theta, psi = euler_from_quaternion(self._quaternion)
        if rotor is not None:  # the attitude outputs carry the harmonics too
            phi, theta = phi + rotor_phi, theta + rotor_theta
        angle_noise = cfg.angle_noise_rad
        values = {
            "p": p,
            "q": q,
            "r": r,
            "ax": truth.ax + accel_bias[0] + accel_noise * noise[3] + accel_vib,
            "ay": truth.ay + accel_bias[1] + accel_noise * noise[4] + accel_vib,
            "az": truth.az + accel_bias[2] + accel_noise * noise[5] + accel_vib,
            "phi": phi + angle_noise * noise[6],
            "theta": theta + angle_noise * noise[7],
            "psi": psi + angle_noise * noise[8],
            "beta": truth.beta + angle_noise * noise[9],
        }
        return _Measurement(t, values, self._quaternion)

    def sample(self, truth: AircraftState) -> AhrsSample | None:
        """The lane's report at ``truth.t_s``, or None when a dropout fault blanks it."""
        t = truth.t_s
        self._history.append(self._measure(truth))
        active = [f for f in self._faults if f.active(t)] if self._faults else []
        latency = self.config.latency_s
        if active:
            latency += sum(f.magnitude for f in active if f.kind == "delay")
        while len(self._history) > 1 and self._history[1].t_s <= t - latency + 1e-12:
            self._history.popleft()
        measured = self._history[0]
        values, quaternion = measured.values, measured.quaternion
        if active:
            faulted = self._faulted(values, active, t)
            if faulted is None:
                return None
            values = faulted
            if any(f.applies_to(a) for f in active for a in ("phi", "theta", "psi")):
                quaternion = quaternion_from_euler(values["phi"], values["theta"], values["psi"])
        self._last_reported = values  # read only (a fault works on a copy)
        sample = AhrsSample(
            lane=self.lane,
            seq=self._seq,
            t_s=t,
            p=values["p"],
            q=values["q"],
            r=values["r"],
            ax=values["ax"],
            ay=values["ay"],
            az=values["az"],
            phi=values["phi"],
            theta=values["theta"],
            psi=values["psi"],
            beta=values["beta"],
            quaternion=quaternion,
        )
        self._seq += 1
        return sample
