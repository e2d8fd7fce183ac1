"""Powered flying control unit (PCU) model (PHYSICS.md section 7, seed 3.7.2).

A valve and ram with mechanical feedback: valve opening ``x_e = (x_i - G x_0)/(G + 1)``, ram
rate ``x_0' = K_v x_e``; hence a first-order lag ``x_0/x_i = (1/G)/(1 + T_act s)`` with
``T_act = (G + 1)/(G K_v)``. The bench's actuator follows its (unit-gain) command with that
lag, and saturates in rate and in position.
"""

from __future__ import annotations

import math

from plant.aircraft import ActuatorSpec
from plant.errors import ModelError


def pcu_time_constant(feedback_gearing: float, valve_gain_per_s: float) -> float:
    """``T_act = (G + 1)/(G K_v)`` of a PCU with feedback gearing ``G`` and ram gain ``K_v``."""
    if feedback_gearing <= 0.0 or valve_gain_per_s <= 0.0:
        raise ModelError("PCU gearing and valve gain must be positive")
    return (feedback_gearing + 1.0) / (feedback_gearing * valve_gain_per_s)


def lag_gain_phase(tau_s: float, frequency_hz: float) -> tuple[float, float]:
    """Gain (dB) and phase (deg, negative = lag) of ``1/(1 + tau s)`` at ``frequency_hz``."""
    wt = 2.0 * math.pi * frequency_hz * tau_s
    return -10.0 * math.log10(1.0 + wt * wt), -math.degrees(math.atan(wt))


def lag_bandwidth_hz(tau_s: float) -> float:
    """The -3 dB frequency ``1/(2 pi tau)`` of a first-order lag."""
    return 1.0 / (2.0 * math.pi * tau_s)


class Actuator:
    """A PCU stepped with an explicit ``dt``: first-order lag, rate limit, position limit.

    Unsaturated, the step is the exact ZOH solution of ``x' = (u - x)/tau``; when the rate
    that step would need exceeds the limit, the surface moves at the limit rate. The command is
    clamped to the position limit first, so the surface never leaves it.
    """

    def __init__(self, spec: ActuatorSpec, position_rad: float = 0.0) -> None:
        self.spec = spec
        self._limit_rad = spec.limit_rad
        self.position_rad = self._clamp(position_rad)
        self._decay_dt = math.nan
        self._decay = 0.0
        self._max_move = 0.0

    def _clamp(self, value: float) -> float:
        # max(-limit, min(limit, value)) by the builtins' own comparisons, minus their calls
        limit = self._limit_rad
        value = value if value < limit else limit
        return value if value > -limit else -limit

    def reset(self, position_rad: float = 0.0) -> float:
        self.position_rad = self._clamp(position_rad)
        return self.position_rad

    def step(self, command_rad: float, dt_s: float) -> float:
        """Advance ``dt_s`` with the command held; return the new surface position (rad)."""
        if dt_s != self._decay_dt:
            if not dt_s > 0.0:
                raise ModelError(f"actuator step must be positive, got {dt_s!r}")
            self._decay_dt = dt_s
            self._decay = math.exp(-dt_s / self.spec.tau_s)
            self._max_move = self.spec.rate_limit_rad_s * dt_s
        target = self._clamp(command_rad)
        position = self.position_rad
        linear = target + (position - target) * self._decay
        max_move = self._max_move
        move = linear - position
        move = move if move < max_move else max_move  # max(-max_move, min(max_move, move))
        move = move if move > -max_move else -max_move
        self.position_rad = self._clamp(position + move)
        return self.position_rad
