"""The wire-floor loop moves the rig's own traffic: as many frames per simulated second, each
decoded and accepted (the loop raises if a receiver missed one)."""

from __future__ import annotations

import pytest

from bench.benchmarks.rig_runs import DEFAULT_SCENARIO, run_rig
from bench.benchmarks.wire_floor import wire_only_speed
from bench.scenario.model import RunMode


def test_wire_floor_moves_as_many_frames_per_sim_second_as_the_rig() -> None:
    summary = run_rig(DEFAULT_SCENARIO, RunMode.LOCKSTEP, 1.0)
    rig_frames = summary["can"]["frames_sent"] + summary["can"]["frames_received"]
    rig_per_sim_s = rig_frames / summary["sim_time_s"]
    speed, frames_per_s = wire_only_speed(1.0)
    assert speed > 0.0
    assert frames_per_s / speed == pytest.approx(rig_per_sim_s, rel=1e-9)
