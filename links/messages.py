"""Wire-neutral messages that cross the links between the plant side and the FCC lanes."""

from __future__ import annotations

import msgspec

from plant.state import AhrsSample, Surfaces

__all__ = ["AhrsSample", "SurfaceCommand"]


class SurfaceCommand(msgspec.Struct, frozen=True):
    """Surface demand from one FCC lane.

    ``surfaces`` holds the lane's demanded positions (rad, see ``plant.state`` for signs).
    ``source_seq`` is the ``seq`` of the AHRS sample the command was computed from: the
    bench matches it against its own send time stamps to measure sample-to-command latency
    without assuming the lane's clock agrees with the bench's. ``t_s`` is the lane's own
    time of computation, informational only.
    """

    lane: str
    source_seq: int
    t_s: float
    surfaces: Surfaces
