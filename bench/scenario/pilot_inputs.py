"""Pilot input waveforms on each axis: step, doublet, ramp and sine sweep.

Each waveform is a pure function of time, so lockstep and real-time runs see the same inputs.
Amplitudes are surface angles in radians (converted from degrees in the scenario file).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from enum import StrEnum

import msgspec

from plant.state import Surfaces


class Axis(StrEnum):
    """Which surface a pilot input drives."""

    PITCH = "pitch"
    ROLL = "roll"
    YAW = "yaw"
    COLLECTIVE = "collective"
    """A helicopter's collective lever (an aircraft with a collective actuator only)."""


class WaveformKind(StrEnum):
    """Shape of a pilot input."""

    STEP = "step"
    DOUBLET = "doublet"
    RAMP = "ramp"
    SWEEP = "sweep"


class PilotInput(msgspec.Struct, frozen=True):
    """One input on one axis.

    ``step``: ``amplitude`` from ``start_s`` (for ``duration_s`` if given, else for ever).
    ``doublet``: ``+amplitude`` for ``duration_s / 2`` then ``-amplitude`` for the same.
    ``ramp``: linear from 0 at ``start_s`` to ``amplitude`` at ``start_s + duration_s``, held.
    ``sweep``: linear-frequency chirp from ``f0_hz`` to ``f1_hz`` over ``duration_s``.
    """

    axis: Axis
    kind: WaveformKind
    start_s: float
    amplitude_rad: float
    duration_s: float | None = None
    f0_hz: float = 0.1
    f1_hz: float = 2.0

    def value(self, t_s: float) -> float:
        """The input's surface angle (rad) at time ``t_s``."""
        tau = t_s - self.start_s
        if tau < 0.0:
            return 0.0
        duration = self.duration_s
        if self.kind is WaveformKind.STEP:
            return self.amplitude_rad if duration is None or tau < duration else 0.0
        assert duration is not None  # validated by the scenario loader for the other kinds
        if self.kind is WaveformKind.DOUBLET:
            if tau < duration / 2.0:
                return self.amplitude_rad
            return -self.amplitude_rad if tau < duration else 0.0
        if self.kind is WaveformKind.RAMP:
            return self.amplitude_rad * min(tau / duration, 1.0)
        if tau >= duration:
            return 0.0
        rate = (self.f1_hz - self.f0_hz) / duration
        phase = 2.0 * math.pi * (self.f0_hz * tau + 0.5 * rate * tau * tau)
        return self.amplitude_rad * math.sin(phase)


def pilot_surfaces(inputs: Sequence[PilotInput], t_s: float) -> Surfaces:
    """Sum every input on each axis into the pilot's surface demand at ``t_s``."""
    eta = xi = zeta = collective = 0.0
    for pilot_input in inputs:
        value = pilot_input.value(t_s)
        if pilot_input.axis is Axis.PITCH:
            eta += value
        elif pilot_input.axis is Axis.ROLL:
            xi += value
        elif pilot_input.axis is Axis.YAW:
            zeta += value
        else:
            collective += value
    return Surfaces(eta, xi, zeta, collective)
