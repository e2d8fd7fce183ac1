"""How long and how often each benchmark runs: the quick smoke profile and the full one."""

from __future__ import annotations

import msgspec


class BenchProfile(msgspec.Struct, frozen=True):
    """Durations (s) and repeat counts; medians are taken over ``repeats``."""

    name: str
    repeats: int
    lockstep_s: float
    realtime_s: float
    realtime_repeats: int
    memory_s: float
    memory_window_s: float
    scaling_s: float
    process_lanes_s: float
    pingpong_count: int
    codec_count: int


QUICK = BenchProfile(
    name="quick",
    repeats=3,
    lockstep_s=1.0,
    realtime_s=3.0,
    realtime_repeats=1,
    memory_s=6.0,
    memory_window_s=2.0,
    scaling_s=0.5,
    process_lanes_s=4.0,
    pingpong_count=500,
    codec_count=300,
)

FULL = BenchProfile(
    name="full",
    repeats=5,
    lockstep_s=5.0,
    realtime_s=30.0,
    realtime_repeats=3,
    memory_s=60.0,
    memory_window_s=10.0,
    scaling_s=4.0,
    process_lanes_s=10.0,
    pingpong_count=5000,
    codec_count=3000,
)
