"""The fault schedule of a scenario: what goes wrong, where and when."""

from __future__ import annotations

from enum import StrEnum

import msgspec


class FaultKind(StrEnum):
    """Faults a scenario can schedule.

    Sensor faults act on one AHRS lane signal (``hardover`` ... ``intermittent``);
    ``garbage_frames`` floods a lane's CAN bus with malformed frames; ``lane_kill`` stops a
    lane's FCC (SIGKILL of its process in multi-process runs, its computation in-process).
    Process lanes only: ``lane_hang`` SIGSTOPs the lane process (with ``duration_s``, SIGCONT
    after it), ``lane_slow_clock`` starts the lane on a clock running ``magnitude`` times real
    time, ``lane_late_start`` starts its computing ``t_s`` seconds after the lane's own loop
    starts (which is a little before the run's first cycle: 0.06-0.3 s here, the bench's
    warm-up and set-up after the lanes are ready).
    """

    HARDOVER = "hardover"
    STUCK = "stuck"
    DRIFT = "drift"
    NOISE = "noise"
    DROPOUT = "dropout"
    DELAY = "delay"
    INTERMITTENT = "intermittent"
    GARBAGE_FRAMES = "garbage_frames"
    LANE_KILL = "lane_kill"
    LANE_HANG = "lane_hang"
    LANE_SLOW_CLOCK = "lane_slow_clock"
    LANE_LATE_START = "lane_late_start"


SENSOR_FAULT_KINDS = frozenset(
    {
        FaultKind.HARDOVER,
        FaultKind.STUCK,
        FaultKind.DRIFT,
        FaultKind.NOISE,
        FaultKind.DROPOUT,
        FaultKind.DELAY,
        FaultKind.INTERMITTENT,
    }
)

PROCESS_FAULT_KINDS = frozenset(
    {FaultKind.LANE_HANG, FaultKind.LANE_SLOW_CLOCK, FaultKind.LANE_LATE_START}
)
"""Faults that only a lane running as its own process can have."""


class ScheduledFault(msgspec.Struct, frozen=True):
    """One fault: at ``t_s`` on ``lane``'s ``signal``.

    ``magnitude`` is in the signal's SI unit for hardover (value), drift (per second) and
    noise (sigma); seconds for delay; frames per second for garbage frames; the clock rate for
    ``lane_slow_clock`` (0.5: half speed); unused otherwise.
    ``duration_s`` of ``None`` means until the end of the run.
    """

    t_s: float
    lane: str
    kind: FaultKind
    signal: str = "*"
    magnitude: float = 0.0
    duration_s: float | None = None
