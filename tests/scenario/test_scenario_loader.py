"""Scenario files: conversion to SI, defaults, and errors that name the file and the key."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from bench.errors import ScenarioError
from bench.paths import configs_dir
from bench.scenario.faults import FaultKind
from bench.scenario.loader import load_scenario
from bench.scenario.model import RunMode
from bench.scenario.pilot_inputs import Axis, PilotInput, WaveformKind, pilot_surfaces
from plant.state import GRAVITY_M_S2


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "scenario.toml"
    path.write_text(text)
    return path


def test_units_are_converted_to_si(tmp_path: Path) -> None:
    path = write(
        tmp_path,
        """
        mode = "realtime"
        duration_s = 5
        [rates]
        plant_hz = 1000
        ahrs_hz = 250
        [[inputs]]
        axis = "pitch"
        kind = "step"
        start_s = 1.0
        amplitude_deg = 2.0
        [[faults]]
        t_s = 2.0
        lane = "B"
        signal = "q"
        kind = "hardover"
        magnitude = 30.0
        [[faults]]
        t_s = 3.0
        lane = "C"
        signal = "az"
        kind = "drift"
        magnitude = 0.5
        """,
    )
    scenario = load_scenario(path)
    assert scenario.mode is RunMode.REALTIME
    assert scenario.rates.ahrs_hz == 250.0
    assert scenario.inputs[0].amplitude_rad == pytest.approx(math.radians(2.0), rel=1e-15)
    hardover, drift = scenario.faults
    assert hardover.kind is FaultKind.HARDOVER
    assert hardover.magnitude == pytest.approx(math.radians(30.0), rel=1e-15)
    assert drift.magnitude == pytest.approx(0.5 * GRAVITY_M_S2, rel=1e-15)
    assert scenario.name == "scenario"


@pytest.mark.parametrize(
    ("text", "key", "fragment"),
    [
        ("duraton_s = 3", "duraton_s", "unknown key"),
        ("duration_s = 'long'", "duration_s", "expected a number"),
        ("duration_s = nan", "duration_s", "finite"),
        ("mode = 'fast'", "mode", "expected one of"),
        ("[rates]\nplant_hz = 1000\nfcc_hz = 300", "rates.fcc_hz", "must divide"),
        (
            "[[inputs]]\naxis = 'pitch'\nkind = 'doublet'\namplitude_deg = 1",
            "inputs[0].duration_s",
            "needs a duration",
        ),
        ("[[inputs]]\naxis = 'pitch'\nkind = 'step'", "inputs[0].amplitude_deg", "missing"),
        (
            "duration_s = 2\n[[faults]]\nt_s = 5\nlane = 'A'\nkind = 'stuck'",
            "faults[0].t_s",
            "after the end",
        ),
        ("[links.can]\nlog_formats = ['pcap']", "links.can.log_formats", "unknown log format"),
        ("[redundancy]\narchitecture = 'quadruplex'", "redundancy.architecture", "expected one of"),
    ],
)
def test_errors_name_file_and_key(tmp_path: Path, text: str, key: str, fragment: str) -> None:
    path = write(tmp_path, text)
    with pytest.raises(ScenarioError) as caught:
        load_scenario(path)
    message = str(caught.value)
    assert str(path) in message
    assert f": {key}:" in message
    assert fragment in message


def test_an_unknown_scenario_name_lists_the_shipped_ones() -> None:
    with pytest.raises(ScenarioError) as caught:
        load_scenario("no_such_scenario")
    message = str(caught.value)
    assert "no scenario 'no_such_scenario'" in message
    for path in (configs_dir() / "scenarios").glob("*.toml"):
        assert path.stem in message


def test_missing_and_invalid_files_are_scenario_errors(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match="file not found"):
        load_scenario(tmp_path / "absent.toml")
    with pytest.raises(ScenarioError, match="not valid TOML"):
        load_scenario(write(tmp_path, "duration_s = = 3"))


def test_waveforms() -> None:
    step = PilotInput(Axis.PITCH, WaveformKind.STEP, start_s=1.0, amplitude_rad=0.1)
    doublet = PilotInput(Axis.ROLL, WaveformKind.DOUBLET, 0.0, 0.2, duration_s=2.0)
    ramp = PilotInput(Axis.YAW, WaveformKind.RAMP, 0.0, 0.3, duration_s=3.0)
    assert step.value(0.999) == 0.0
    assert step.value(1.0) == 0.1
    assert doublet.value(0.5) == 0.2
    assert doublet.value(1.5) == -0.2
    assert doublet.value(2.5) == 0.0
    assert ramp.value(1.5) == pytest.approx(0.15)
    assert ramp.value(10.0) == pytest.approx(0.3)
    surfaces = pilot_surfaces([step, doublet, ramp], 1.5)
    assert (surfaces.eta_rad, surfaces.xi_rad) == (0.1, -0.2)
    assert surfaces.zeta_rad == pytest.approx(0.15)


def test_sweep_frequency_rises_linearly() -> None:
    sweep = PilotInput(
        Axis.PITCH, WaveformKind.SWEEP, 0.0, 1.0, duration_s=10.0, f0_hz=0.5, f1_hz=2.5
    )
    times = [i * 1e-3 for i in range(10_000)]
    values = [sweep.value(t) for t in times]
    crossings = [t for t, a, b in zip(times[1:], values, values[1:], strict=False) if a < 0 <= b]
    # instantaneous frequency f0 + (f1 - f0) t / T: upward zero crossings one period apart
    for first, second in ((crossings[0], crossings[1]), (crossings[-2], crossings[-1])):
        midpoint = 0.5 * (first + second)
        assert 1.0 / (second - first) == pytest.approx(0.5 + 0.2 * midpoint, rel=0.01)
    assert sweep.value(10.5) == 0.0
