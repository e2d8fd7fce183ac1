"""The no-fault replay: the same run without its faults, state for state (flown first in
lockstep, or beside a real-time run in a helper process); and a failure during a pilot input
measured against it instead of against the pre-event state."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from msgspec.structs import replace

from bench.recording import read_signals
from bench.run_description import describe
from bench.runner.reference_process import ReferenceProcess
from bench.runner.reference_replay import replay_without_faults
from bench.runner.run import RunOptions, run_scenario
from bench.scenario.faults import FaultKind, ScheduledFault
from bench.scenario.loader import load_scenario
from bench.scenario.model import OverloadAction, RunMode

QUIET = {"zenoh": False, "mavlink": False, "report": False}


def test_the_replay_is_the_run_without_its_faults_bit_for_bit(tmp_path: Path) -> None:
    scenario = replace(load_scenario("triplex_gyro_hardover"), duration_s=2.0)
    track = replay_without_faults(describe(scenario), scenario.duration_s)
    healthy = replace(scenario, faults=())
    run_scenario(healthy, RunOptions(out=tmp_path / "run", **QUIET))
    table = read_signals(tmp_path / "run" / "signals.csv")
    times = np.asarray(table.column("t_s"))
    replayed = [track.at(float(t)) for t in times]
    assert all(values is not None for values in replayed)
    q_dps = np.array([math.degrees(values[3]) for values in replayed if values is not None])
    nz_g = np.array([values[6] for values in replayed if values is not None])
    assert np.array_equal(q_dps, np.asarray(table.column("q_dps")))
    assert np.array_equal(nz_g, np.asarray(table.column("nz_g")))


def test_a_failure_during_the_doublet_is_not_blamed_for_the_doublet(tmp_path: Path) -> None:
    """The issue's case: a lane failed during a pilot doublet. Against the pre-event state
    the doublet's own motion counts (about 0.24 g here, above the 0.2 g limit); against the
    run without the fault, the hardover's own transient is a small fraction of that."""
    base = load_scenario("triplex_gyro_hardover")
    fault = ScheduledFault(
        t_s=1.5, lane="B", kind=FaultKind.HARDOVER, signal="q", magnitude=math.radians(20.0)
    )
    scenario = replace(base, duration_s=3.0, faults=(fault,))
    track = replay_without_faults(describe(scenario), scenario.duration_s)
    options = RunOptions(
        out=tmp_path / "run", transient_reference=track, zenoh=False, mavlink=False
    )
    outcome = run_scenario(scenario, options)  # with its report
    (transient,) = [t for t in outcome.summary["transients"] if t["event"] == "lane_failed"]
    assert transient["reference"] == "no_fault_replay"
    assert transient["peak_delta_nz_g"] > 0.2  # the doublet's motion, kept as the raw figure
    assert transient["vs_reference_nz_g"] < 0.05
    assert transient["vs_reference_q_dps"] < 0.5 * transient["peak_delta_q_dps"]
    nz = next(c for c in outcome.summary["criteria"] if c["name"] == "max_transient_nz_g")
    assert nz["value"] == pytest.approx(transient["vs_reference_nz_g"])  # judged on it
    page = (tmp_path / "run" / "report.html").read_text(encoding="utf-8")
    assert "vs no-fault replay" in page
    assert f"{transient['vs_reference_nz_g']:.4g}" in page


def _doublet_hardover(duration_s: float) -> tuple[ScheduledFault, ...]:
    return (
        ScheduledFault(
            t_s=1.5, lane="B", kind=FaultKind.HARDOVER, signal="q", magnitude=math.radians(20.0)
        ),
    )


def test_the_reference_process_flies_the_replay_state_for_state() -> None:
    """What a real-time run's helper hands over is the lockstep replay, bit for bit."""
    scenario = replace(
        load_scenario("triplex_gyro_hardover"), duration_s=1.0, faults=_doublet_hardover(1.0)
    )
    track = replay_without_faults(describe(scenario), scenario.duration_s)
    reference = ReferenceProcess(scenario, describe(scenario).seed, scenario.duration_s)
    try:
        reference.wait_until(scenario.duration_s)
        assert reference.failure is None
        assert reference.ready_until(scenario.duration_s)
        steps = len(track.values)
        times = [k * track.dt_s for k in range(1, steps + 1)]
        assert [reference.at(t) for t in times] == [track.at(t) for t in times]
        assert reference.at(0.0) is None and reference.at((steps + 1) * track.dt_s) is None
    finally:
        reference.close()


def test_a_real_time_run_measures_its_transient_against_the_reference_beside_it(
    tmp_path: Path,
) -> None:
    """The doublet case in real time with ``fault_replay``: the reference is flown beside
    the run, and with the lanes in the bench's process the run computes what the lockstep
    run computes, so the transient's figures are the lockstep run's, whatever the host's
    timing (low rates; judged on its transient, not on its timing)."""
    base = load_scenario("triplex_gyro_hardover")
    rates = replace(base.rates, plant_hz=200.0, ahrs_hz=100.0, fcc_hz=100.0)
    scenario = replace(base, duration_s=3.0, faults=_doublet_hardover(3.0), rates=rates)
    common = {"fault_replay": True, "zenoh": False, "mavlink": False, "report": False}
    lockstep = run_scenario(
        scenario, RunOptions(mode=RunMode.LOCKSTEP, out=tmp_path / "lockstep", **common)
    )
    realtime = run_scenario(
        scenario,
        RunOptions(
            mode=RunMode.REALTIME,
            out=tmp_path / "realtime",
            force=True,
            on_overload=OverloadAction.CONTINUE,
            warm_up=False,
            mcap=False,
            **common,
        ),
    )
    assert "transient_reference_error" not in realtime.summary
    (expected,) = [t for t in lockstep.summary["transients"] if t["event"] == "lane_failed"]
    (measured,) = [t for t in realtime.summary["transients"] if t["event"] == "lane_failed"]
    assert measured["reference"] == "no_fault_replay"
    assert measured == expected
    assert measured["vs_reference_nz_g"] < 0.5 * measured["peak_delta_nz_g"]
