"""Ctrl-C and SIGTERM stop a run between two cycles: nothing half written, nothing lost."""

from __future__ import annotations

import json
import os
import signal
import socket
import threading
from pathlib import Path
from typing import Any

import can
import pytest

from bench.recording.readers import read_signals
from bench.runner import run as run_module
from bench.runner.run import RunOptions, run_scenario
from bench.runner.stop_signals import StopRequest, TerminatedError, stop_on_signals
from bench.scenario.loader import load_scenario
from bench.scenario.model import RunMode, Scenario


def test_the_first_signal_is_noted_and_raised_at_the_check_a_second_at_once() -> None:
    request = StopRequest()
    request.check()  # nothing noted: nothing raised
    request.note(signal.SIGTERM, None)
    with pytest.raises(TerminatedError):
        request.check()
    with pytest.raises(KeyboardInterrupt):
        request.note(signal.SIGINT, None)
    interrupt = StopRequest()
    interrupt.note(signal.SIGINT, None)
    with pytest.raises(KeyboardInterrupt):
        interrupt.check()


def test_handlers_are_installed_for_the_block_and_restored_after() -> None:
    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    with stop_on_signals() as request:
        assert signal.getsignal(signal.SIGINT) == request.note
        assert signal.getsignal(signal.SIGTERM) == request.note
        os.kill(os.getpid(), signal.SIGTERM)  # noted, not raised
        assert request.signum == signal.SIGTERM
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before


def test_an_ignored_signal_stays_ignored() -> None:
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with stop_on_signals():
            assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGINT, previous)


def test_a_lockstep_run_cut_by_ctrl_c_holds_exactly_its_completed_cycles(tmp_path: Path) -> None:
    """The signal lands somewhere inside a cycle; the run stops before the next one, and the
    CAN log and signals.csv hold every frame and row of the cycles done, none twice."""
    scenario = load_scenario("triplex_pitch_sas")
    out = tmp_path / "cut"
    summary = _run_cut_by_ctrl_c(scenario, RunMode.LOCKSTEP, 60.0, out)
    assert summary["timing"]["warm_up_cycles"] == 0  # lockstep: no warm-up
    dt = 1.0 / scenario.rates.plant_hz
    cycles = round(summary["sim_time_s"] / dt)
    assert 0 < cycles < round(60.0 / dt)
    # lane A's bus: 10 AHRS frames at each phase-0 cycle, lane A's 3 commands at phase 1
    ahrs = sum(1 for k in range(cycles) if k % 5 == 0)
    commands = sum(1 for k in range(cycles) if k % 5 == 1)
    frames = list(can.LogReader(out / "can-A.log"))
    assert len(frames) == 10 * ahrs + 3 * commands
    times = read_signals(out / "signals.csv").column("t_s")
    every = round(scenario.rates.plant_hz / scenario.rates.record_hz)
    assert len(times) == cycles // every
    assert len(set(times.tolist())) == len(times)


@pytest.mark.realtime
def test_ctrl_c_during_the_warm_up_ends_the_run_before_its_first_cycle(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(run_module, "WARM_UP_S", 60.0)  # long enough for the signal to land in
    out = tmp_path / "cut"
    summary = _run_cut_by_ctrl_c(load_scenario("triplex_pitch_sas"), RunMode.REALTIME, 1.0, out)
    assert summary["sim_time_s"] == 0.0
    assert summary["timing"]["warm_up_cycles"] == 0
    assert list(can.LogReader(out / "can-A.log")) == []
    assert read_signals(out / "signals.csv").column("t_s").size == 0


def _run_cut_by_ctrl_c(
    scenario: Scenario, mode: RunMode, duration_s: float, out: Path
) -> dict[str, Any]:
    """Run ``scenario`` into ``out`` with a SIGINT 2 s after the start; its summary.json,
    checked to say interrupted, as the outcome does."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sink:
        sink.bind(("127.0.0.1", 0))
        options = RunOptions(
            mode=mode,
            duration_s=duration_s,
            out=out,
            zenoh=False,
            mavlink_url=f"udpout:127.0.0.1:{sink.getsockname()[1]}",
            report=False,
        )
        timer = threading.Timer(2.0, os.kill, (os.getpid(), signal.SIGINT))
        timer.start()
        try:
            outcome = run_scenario(scenario, options)
        finally:
            timer.cancel()
    summary: dict[str, Any] = json.loads((out / "summary.json").read_text())
    assert outcome.summary["verdict"] == summary["verdict"] == "interrupted"
    return summary
