"""The helicopter SAS of one FCC lane (seed 3.9.3, PHYSICS.md section 10).

Series, limited-authority: each axis adds a clipped SAS part to the pilot's cyclic or pedal.

* pitch: ``sas = trim - G(theta_n - datum) - K_q q_n``, ``theta_n`` and ``q_n`` through the
  rotor-harmonic notches; the datum is the attitude at engagement plus the stick position
  fed forward through a lag (stick cancellation, so the SAS does not fight the pilot);
  ``G`` has two slopes, the steeper within ``inner`` (about 5 deg), held beyond ``hold``
  (about 18 deg); ``trim`` (the trim wheel) sets the actuator's null.
* roll: the attitude error is held proportionally up to ``hold`` (about 7 deg of bank); the
  excess goes through a washout, so a large bank demanded by the stick is held by the rate
  loop and does not saturate the actuator in the steady state; roll rate and roll angle go
  through the harmonic notches and a lag-plane notch; an optional phase advance follows;
  authority about 2 deg of blade angle.
* yaw: ``sas = -(K_r r_n + K_ay a_y)``.
* collective (when configured): ``sas = -K_nz lag(nz - nz_datum)``, the normal acceleration
  (g) through a first-order lag: a heave acceleration is opposed by the collective, the lag
  keeps rotor-harmonic and sensor noise off the collective actuator. ``nz_datum`` is the
  1 g of the attitude at engagement, ``cos theta cos phi`` (one noisy accelerometer sample
  as the datum would be a standing collective offset, and the aircraft would drift off in
  heave). Without a collective law the collective is the pilot's.

The attitude signals are the lane's voted ones (mid-value of three, average of two).
"""

from __future__ import annotations

import math

from bench.fcc.filters import notch_filter
from bench.fcc.heli_config import HeliCollectiveConfig, HeliSasConfig
from bench.fcc.heli_filters import ScalarFilter, first_order_lag, phase_advance, washout
from bench.fcc.laws import LawsOutput, _limited
from plant.state import Surfaces


def _chain(filters: list[ScalarFilter], value: float) -> float:
    for f in filters:
        value = f.update(value)
    return value


def two_slope(error: float, inner: float, hold: float, k_inner: float, k_outer: float) -> float:
    """``k_inner e`` within ``inner``, then ``k_outer`` more per unit out to ``hold``, held."""
    size = abs(error)
    if size <= inner:
        return k_inner * error
    value = k_inner * inner + k_outer * (min(size, hold) - inner)
    return math.copysign(value, error)


class HelicopterSas:
    """One lane's helicopter SAS, stepped every ``dt_s``."""

    def __init__(self, config: HeliSasConfig, dt_s: float) -> None:
        self.config = config
        self.dt_s = dt_s

        def notches(extra: bool) -> list[ScalarFilter]:
            designs = [notch_filter(n, dt_s, "laws.helicopter.notch") for n in config.notches]
            if extra and config.lag_plane_notch is not None:
                designs.append(notch_filter(config.lag_plane_notch, dt_s, "laws.helicopter.roll"))
            return [ScalarFilter(d) for d in designs]

        self._theta_n, self._q_n = notches(False), notches(False)
        self._phi_n, self._p_n = notches(True), notches(True)
        self._r_n = notches(False)
        pitch, roll = config.pitch, config.roll
        self._pitch_stick = ScalarFilter(first_order_lag(pitch.stick_lag_s, dt_s))
        self._roll_stick = ScalarFilter(first_order_lag(roll.stick_lag_s, dt_s))
        self._roll_washout = ScalarFilter(washout(roll.washout_s, dt_s))
        self._advance = None
        if roll.lead_s > 0.0:
            self._advance = ScalarFilter(phase_advance(roll.lead_s, roll.lag_s, dt_s))
        law = config.collective
        self._collective: tuple[HeliCollectiveConfig, ScalarFilter] | None = None
        if law is not None:
            self._collective = (law, ScalarFilter(first_order_lag(law.lag_s, dt_s)))
        self._datum: tuple[float, float] | None = None
        self._nz_datum = 1.0

    def _engage(self, theta: float, phi: float) -> tuple[float, float]:
        """First step: the attitude and normal-acceleration datums, and every filter at rest
        on its input."""
        for chain, value in (
            (self._theta_n, theta),
            (self._phi_n, phi),
            (self._q_n, 0.0),
            (self._p_n, 0.0),
            (self._r_n, 0.0),
        ):
            for f in chain:
                f.reset(value)
        self._datum = (theta, phi)
        self._nz_datum = math.cos(theta) * math.cos(phi)
        return self._datum

    def update(
        self,
        rates: tuple[float, float, float],
        theta: float,
        phi: float,
        ay: float,
        pilot: Surfaces,
        nz_g: float = 1.0,
    ) -> LawsOutput:
        """One FCC step: voted ``(p, q, r)`` rad/s, attitudes rad, ``a_y`` m/s^2, pilot input,
        voted normal load factor ``nz_g`` (g; only the collective law reads it)."""
        p, q, r = rates
        datum = self._datum or self._engage(theta, phi)
        pitch, roll, yaw = self.config.pitch, self.config.roll, self.config.yaw

        theta_n, q_n = _chain(self._theta_n, theta), _chain(self._q_n, q)
        error = theta_n - datum[0] - self._pitch_stick.update(pitch.stick_gain * pilot.eta_rad)
        held = two_slope(
            error, pitch.inner_rad, pitch.hold_rad, pitch.attitude_gain, pitch.outer_gain
        )
        eta_sas = pitch.trim_rad - held - pitch.rate_gain_s * q_n

        phi_n, p_n = _chain(self._phi_n, phi), _chain(self._p_n, p)
        bank = phi_n - datum[1] - self._roll_stick.update(roll.stick_gain * pilot.xi_rad)
        inside = max(-roll.hold_rad, min(roll.hold_rad, bank))
        attitude = roll.attitude_gain * (inside + self._roll_washout.update(bank - inside))
        xi_sas = -(attitude + roll.rate_gain_s * p_n)
        if self._advance is not None:
            xi_sas = self._advance.update(xi_sas)

        zeta_sas = -(yaw.rate_gain_s * _chain(self._r_n, r) + yaw.lateral_accel_gain * ay)

        eta, eta_c, eta_hit = _limited(pilot.eta_rad, eta_sas, pitch.authority_rad)
        xi, xi_c, xi_hit = _limited(pilot.xi_rad, xi_sas, roll.authority_rad)
        zeta, zeta_c, zeta_hit = _limited(pilot.zeta_rad, zeta_sas, yaw.authority_rad)
        collective, collective_c, collective_hit = pilot.collective_rad, 0.0, False
        if self._collective is not None:
            law, nz_lag = self._collective
            collective_sas = -law.nz_gain_rad_per_g * nz_lag.update(nz_g - self._nz_datum)
            collective, collective_c, collective_hit = _limited(
                pilot.collective_rad, collective_sas, law.authority_rad
            )
        hits = (
            ("eta", eta_hit),
            ("xi", xi_hit),
            ("zeta", zeta_hit),
            ("collective", collective_hit),
        )
        return LawsOutput(
            Surfaces(eta, xi, zeta, collective),
            Surfaces(eta_c, xi_c, zeta_c, collective_c),
            frozenset(axis for axis, hit in hits if hit),
            pitch.rate_gain_s,
        )

    def filters(self) -> dict[str, list[ScalarFilter]]:
        """The discretised filters on each signal path (for their frequency responses)."""
        chains = {
            "theta": self._theta_n,
            "q": self._q_n,
            "phi": self._phi_n,
            "p": self._p_n,
            "r": self._r_n,
        }
        if self._advance is not None:
            chains["roll_advance"] = [self._advance]
        if self._collective is not None:
            chains["nz"] = [self._collective[1]]
        return chains
