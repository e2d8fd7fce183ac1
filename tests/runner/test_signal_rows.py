"""The rows of ``signals.csv``: snapshotted in the cycle, built and written in slack time.

Every row must be there, at its own step, and the no-SAS columns must be the shadow aircraft's
state at that same step, whether the slack came in lockstep (all of it) or real time (what the
1 ms cycles leave).
"""

from __future__ import annotations

import math
import socket
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from bench.paths import configs_dir
from bench.recording.readers import read_signals
from bench.runner.comparison import NoSasShadow
from bench.runner.run import RunOptions, run_scenario
from bench.scenario.loader import load_scenario
from bench.scenario.model import OverloadAction, RunMode
from plant.aircraft import load_aircraft

NOSAS = {"q_dps": "q", "theta_deg": "theta", "alpha_deg": "alpha", "phi_deg": "phi"}


def _run(tmp_path: Path, mode: RunMode, duration_s: float, port: int) -> Path:
    scenario = load_scenario("triplex_pitch_sas")
    options = RunOptions(
        mode=mode,
        duration_s=duration_s,
        out=tmp_path / mode.value,
        zenoh=False,
        mavlink_url=f"udpout:127.0.0.1:{port}",
        report=False,
        # every row is judged here, not the timing: a slow or busy host flies the whole run
        force=True,
        on_overload=OverloadAction.CONTINUE,
    )
    run_scenario(scenario, options)
    return tmp_path / mode.value / "signals.csv"


def _assert_rows_complete_with_the_shadow_at_their_step(csv: Path, duration_s: float) -> None:
    scenario = load_scenario("triplex_pitch_sas")
    rates = scenario.rates
    dt_s = 1.0 / rates.plant_hz
    every = round(rates.plant_hz / rates.record_hz)
    table = read_signals(csv)
    times = table.column("t_s")
    expected = np.arange(1, round(duration_s * rates.record_hz) + 1) * every * dt_s
    np.testing.assert_allclose(times, expected, rtol=0.0, atol=1e-9)
    shadow = NoSasShadow(
        load_aircraft(scenario.aircraft, configs_dir() / "aircraft"), scenario.inputs, dt_s
    )
    for index in range(len(times)):
        assert shadow.catch_up((index + 1) * every)
        state = shadow.state
        for column, field in NOSAS.items():
            want = math.degrees(getattr(state, field))
            assert table.column(f"{column}_nosas")[index] == want, (column, index)


def test_lockstep_rows_are_complete_and_the_shadow_matches_each_step(tmp_path: Path) -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sink:
        sink.bind(("127.0.0.1", 0))
        csv = _run(tmp_path, RunMode.LOCKSTEP, 2.0, sink.getsockname()[1])
    _assert_rows_complete_with_the_shadow_at_their_step(csv, 2.0)


@pytest.mark.realtime
def test_realtime_rows_are_complete_and_the_shadow_matches_each_step(
    tmp_path: Path, free_port: Callable[..., int]
) -> None:
    csv = _run(tmp_path, RunMode.REALTIME, 2.0, free_port(socket.SOCK_DGRAM))
    _assert_rows_complete_with_the_shadow_at_their_step(csv, 2.0)
