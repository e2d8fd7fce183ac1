"""Random in-range values for the CAN link tests (imported by the test modules)."""

from __future__ import annotations

import math
import random
from collections.abc import Callable

from links.can.pilot_controls import PilotControls
from links.messages import SurfaceCommand
from plant.state import GRAVITY_M_S2, AhrsSample, Surfaces


def random_sample(rng: random.Random, lane: str, seq: int) -> AhrsSample:
    """An AHRS sample with every value inside the default ID map's ranges."""
    rate = math.radians(400.0)
    return AhrsSample(
        lane=lane,
        seq=seq,
        t_s=seq * 0.005,
        p=rng.uniform(-rate, rate),
        q=rng.uniform(-rate, rate),
        r=rng.uniform(-rate, rate),
        ax=rng.uniform(-15.0, 15.0) * GRAVITY_M_S2,
        ay=rng.uniform(-15.0, 15.0) * GRAVITY_M_S2,
        az=rng.uniform(-15.0, 15.0) * GRAVITY_M_S2,
        phi=rng.uniform(-3.0, 3.0),
        theta=rng.uniform(-1.5, 1.5),
        psi=rng.uniform(-math.pi, math.pi),
        beta=rng.uniform(-1.5, 1.5),
        quaternion=(1.0, 0.0, 0.0, 0.0),
    )


def random_surfaces(rng: random.Random) -> Surfaces:
    """Surface positions or commands inside +-40 deg, a collective's included."""
    limit = math.radians(40.0)
    return Surfaces(
        eta_rad=rng.uniform(-limit, limit),
        xi_rad=rng.uniform(-limit, limit),
        zeta_rad=rng.uniform(-limit, limit),
        collective_rad=rng.uniform(-limit, limit),
    )


def random_command(rng: random.Random, lane: str, source_seq: int) -> SurfaceCommand:
    """A surface command of ``lane`` computed from sample ``source_seq``."""
    return SurfaceCommand(
        lane=lane, source_seq=source_seq, t_s=source_seq * 0.005, surfaces=random_surfaces(rng)
    )


def random_pilot(rng: random.Random) -> PilotControls:
    """Pilot controls inside their ranges."""
    return PilotControls(
        pitch=rng.uniform(-1.0, 1.0),
        roll=rng.uniform(-1.0, 1.0),
        yaw=rng.uniform(-1.0, 1.0),
        throttle=rng.uniform(0.0, 1.0),
        collective=rng.uniform(-1.0, 1.0),
    )


def angle_error(a: float, b: float) -> float:
    """|a - b| wrapped into [0, pi]."""
    return abs(math.remainder(a - b, 2.0 * math.pi))


def at(t: float) -> Callable[[], float]:
    """A clock that always reads ``t``."""
    return lambda: t
