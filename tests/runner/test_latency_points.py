"""The two latency points of a run: a command's arrival and its application by the manager.

In lockstep the clock is the cycle's, so both are exact: lane i (of the staggered FCC frame)
answers 1 + i cycles after the sample, and every command is applied at the manager's cycle."""

from __future__ import annotations

import pytest

from bench.benchmarks.rig_runs import DEFAULT_SCENARIO, run_rig
from bench.scenario.loader import load_scenario
from bench.scenario.model import RunMode


def test_lockstep_arrival_follows_the_stagger_and_application_the_manager_cycle() -> None:
    rates = load_scenario(DEFAULT_SCENARIO).rates
    cycle_us = 1e6 / rates.plant_hz
    manager_cycle = round(rates.plant_hz / rates.fcc_hz) - 1
    summary = run_rig(DEFAULT_SCENARIO, RunMode.LOCKSTEP, 1.0)
    samples = round(rates.ahrs_hz * 1.0)
    for index, lane in enumerate(("can_A", "can_B", "can_C")):
        received, applied = summary["latency_us"][lane], summary["latency_applied_us"][lane]
        assert received["n"] == applied["n"] == samples
        for key in ("p50", "max"):
            assert received[key] == pytest.approx((1 + index) * cycle_us, abs=1e-6)
            assert applied[key] == pytest.approx(manager_cycle * cycle_us, abs=1e-6)
