"""Pilot control positions as the bench sends them on CANaerospace IDs 400-403 (and 404,
a helicopter's collective lever)."""

from __future__ import annotations

import msgspec


class PilotControls(msgspec.Struct, frozen=True):
    """Normalised inceptor positions: stick, pedals and collective lever -1..1, throttle 0..1.

    ``pitch`` positive aft (nose up), ``roll`` positive right, ``yaw`` positive right pedal,
    ``collective`` positive up (more blade angle, from trim), matching the positive
    deflections of ``plant.state``.
    """

    pitch: float = 0.0
    roll: float = 0.0
    yaw: float = 0.0
    throttle: float = 0.0
    collective: float = 0.0
