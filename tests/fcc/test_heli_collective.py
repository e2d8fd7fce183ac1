"""The helicopter's collective law (normal acceleration through a lag) and its fourth channel:
the law alone against its lag's exact response, the manager voting a lane's collective out,
and the shipped heli_hover_collective flown in lockstep with and without the law (its
command on CAN ID 203, the plant's heave response against an independent design model).
"""

from __future__ import annotations

import cmath
import math
import re
from collections.abc import Callable
from pathlib import Path

import msgspec
import numpy as np
import pytest
from heli_design import collective_design_model, simulated_collective_doublet

from bench.errors import FccConfigError
from bench.fcc.config import RedundancyConfig, load_fcc_config
from bench.fcc.events import EventKind
from bench.fcc.heli_config import HeliCollectiveConfig, HeliSasConfig
from bench.fcc.heli_sas import HelicopterSas
from bench.fcc.redundancy import RedundancyManager, SasState
from bench.recording import read_signals
from bench.runner.run import RunOptions, RunOutcome, run_scenario
from bench.scenario.loader import load_scenario
from bench.scenario.model import RunMode
from links.can.logs import read_log
from links.messages import SurfaceCommand
from plant.aircraft import load_aircraft
from plant.state import Surfaces

FCC_DT = 1.0 / 200.0
DEG = math.radians(1.0)
NAME = "heli_hover_collective"
DURATION_S = 6.0
DOUBLET = (2.0, 0.5, 1.0 * DEG)  # start, half length, amplitude: the scenario's input


def _law(config: HeliCollectiveConfig | None) -> HelicopterSas:
    return HelicopterSas(HeliSasConfig(collective=config), FCC_DT)


# --- the law alone ------------------------------------------------------------------------


def test_the_collective_opposes_normal_acceleration_through_its_lag() -> None:
    gain, lag = 20.0 * DEG, 0.3  # rad per g, s
    sas = _law(HeliCollectiveConfig(gain, lag, 3.0 * DEG))
    theta, phi = 0.06, -0.05
    level = math.cos(theta) * math.cos(phi)  # the 1 g of the attitude: the law's datum
    pilot = Surfaces(collective_rad=0.4 * DEG)
    first = sas.update((0.0, 0.0, 0.0), theta, phi, 0.0, pilot, level)
    assert first.sas.collective_rad == 0.0
    step_g = 0.05
    outputs = [
        sas.update((0.0, 0.0, 0.0), theta, phi, 0.0, pilot, level + step_g) for _ in range(300)
    ]
    # the exact (ZOH) lag's step response, one FCC step late (the lag has no feed-through)
    for k in (1, 60, 180, 299):  # k dt = 5 ms, T, 3 T, 5 T
        expected = -gain * step_g * (1.0 - math.exp(-k * FCC_DT / lag))
        assert outputs[k].sas.collective_rad == pytest.approx(expected, rel=1e-9)
        assert outputs[k].surfaces.collective_rad == pytest.approx(pilot.collective_rad + expected)
    assert outputs[-1].saturated == frozenset()
    # a large acceleration runs the collective series actuator to its stroke, and says so
    for _ in range(300):
        big = sas.update((0.0, 0.0, 0.0), theta, phi, 0.0, pilot, level + 0.5)
    assert big.sas.collective_rad == pytest.approx(-3.0 * DEG)
    assert big.saturated == frozenset({"collective"})


def test_the_discretised_lag_responds_like_the_continuous_one_at_the_crossover() -> None:
    lag = 0.3
    (nz_lag,) = _law(HeliCollectiveConfig(20.0 * DEG, lag, 3.0 * DEG)).filters()["nz"]
    w = 2 * math.pi * 0.5  # the SAS crossover the reports use
    got, want = nz_lag.response_at(w), 1.0 / (1.0 + 1j * w * lag)
    assert 20 * math.log10(abs(got)) == pytest.approx(20 * math.log10(abs(want)), abs=0.01)
    half_step_deg = math.degrees(w * FCC_DT / 2)  # what a ZOH's sample-and-hold adds
    assert math.degrees(cmath.phase(got) - cmath.phase(want)) == pytest.approx(
        -half_step_deg, abs=0.01
    )


def test_without_a_collective_law_the_collective_is_the_pilots() -> None:
    out = _law(None).update((0.0, 0.0, 0.0), 0.0, 0.0, 0.0, Surfaces(collective_rad=0.01), 1.3)
    assert out.surfaces.collective_rad == 0.01 and out.sas.collective_rad == 0.0
    assert "nz" not in _law(None).filters()


# --- the fourth channel through the redundancy manager -------------------------------------


def test_a_lane_whose_collective_departs_is_voted_out_and_isolated() -> None:
    good = Surfaces(0.01, -0.005, 0.002, 0.02)
    bad = msgspec.structs.replace(good, collective_rad=good.collective_rad + 5 * DEG)
    pilot = Surfaces(collective_rad=0.004)
    commands = {lane: SurfaceCommand(lane, 0, 0.0, bad if lane == "B" else good) for lane in "ABC"}
    authority = Surfaces(3 * DEG, 2 * DEG, 5 * DEG, 1.5 * DEG)
    manager = RedundancyManager(RedundancyConfig(), authority, collective=True)
    outputs = [manager.step(k * FCC_DT, FCC_DT, pilot, commands, good) for k in range(8)]
    # the mid-value never takes lane B's collective: the demand is the good lanes' throughout
    for out in outputs:
        assert out.demand.collective_rad == pytest.approx(good.collective_rad, abs=1e-15)
        assert out.sas is SasState.ENGAGED
    failed = [e for out in outputs for e in out.events if e.kind is EventKind.LANE_FAILED]
    assert [(e.lane, e.signal) for e in failed] == [("B", "collective")]
    persistence = RedundancyConfig().output_monitor.persistence
    assert failed[0].t_s == pytest.approx((persistence - 1) * FCC_DT)
    # a manager of an aircraft without a collective neither compares nor sums it
    fixed_wing = RedundancyManager(RedundancyConfig(), authority)
    quiet = [fixed_wing.step(k * FCC_DT, FCC_DT, pilot, commands, good) for k in range(8)]
    assert not [e for out in quiet for e in out.events if e.kind is EventKind.LANE_FAILED]
    assert quiet[-1].demand.collective_rad == pilot.collective_rad


# --- the shipped scenario in lockstep ------------------------------------------------------


ACCEL_FAULT_S = 2.2  # lane B's accelerometer, during the doublet's up half
ACCEL_FAULT = f"""
[[faults]]
t_s = {ACCEL_FAULT_S}
lane = "B"
signal = "az"
kind = "hardover"
magnitude = -1.5
"""


def _variant(tmp: Path, name: str, edit: Callable[[str], str]) -> str:
    path = tmp / f"{name}.toml"
    path.write_text(edit(load_scenario(NAME).path.read_text()))
    return str(path)


@pytest.fixture(scope="module")
def flown(tmp_path_factory: pytest.TempPathFactory) -> dict[str, RunOutcome]:
    """The scenario with and without its collective law, and with lane B's accelerometer
    failing hard over (reading 1.5 g) during the doublet, 6 s each."""
    tmp = tmp_path_factory.mktemp("collective")
    without = _variant(
        tmp, "without", lambda t: re.sub(r"\[fcc\.laws\.helicopter\.collective\][^\[]*", "", t)
    )
    fault = _variant(tmp, "fault", lambda t: t.replace("[criteria]", ACCEL_FAULT + "\n[criteria]"))
    outcomes = {}
    for label, source in (("with", NAME), ("without", without), ("fault", fault)):
        options = RunOptions(
            mode=RunMode.LOCKSTEP,
            duration_s=DURATION_S,
            out=tmp / label,
            zenoh=False,
            mavlink=False,
            report=False,
            mcap=False,
        )
        outcomes[label] = run_scenario(load_scenario(source), options)
    return outcomes


def test_the_collective_command_rides_on_can_and_moves_the_plant(
    flown: dict[str, RunOutcome],
) -> None:
    outcome = flown["with"]
    assert outcome.summary["verdict"] == "pass"
    frames = list(read_log(outcome.folder / "can-A.log"))
    eta = [f for f in frames if f.arbitration_id == 200]
    collective = [f for f in frames if f.arbitration_id == 203]
    assert len(collective) == len(eta) == round(DURATION_S / FCC_DT)  # one with every command
    wire_deg = np.array([float(np.frombuffer(f.data[4:], ">f4")[0]) for f in collective])
    table = read_signals(outcome.folder / "signals.csv")
    t = np.asarray(table.column("t_s"))
    demanded = np.asarray(table.column("collective_cmd_deg"))
    moving = (t >= DOUBLET[0]) & (t < DOUBLET[0] + 3.0)
    assert np.abs(demanded[moving]).max() > 0.5  # the pilot's degree, less what the law takes
    # every demand the PCU got is a lane's command as it crossed the bus (mid-value of three)
    for value in demanded[moving]:
        assert np.abs(wire_deg - value).min() < 1e-9
    position = np.asarray(table.column("collective_deg"))
    assert np.abs(position[moving]).max() > 0.3  # the collective PCU followed
    assert np.asarray(table.column("w_mps"))[moving].min() < -0.2  # and the aircraft climbed
    assert "nz" in outcome.summary["filters"]["paths"]


def test_the_heave_response_is_better_damped_with_the_law(
    flown: dict[str, RunOutcome],
) -> None:
    aircraft = load_aircraft("westland_lynx_hover")
    assert aircraft.state_space is not None
    w_index = aircraft.state_space.states.index("w")
    scenario = load_scenario(NAME)
    sas = load_fcc_config(scenario.fcc, scenario.path, scenario.architecture).laws.helicopter
    assert sas is not None and sas.collective is not None
    figures = {}
    for label, config in (
        ("with", sas),
        ("without", msgspec.structs.replace(sas, collective=None)),
    ):
        table = read_signals(flown[label].folder / "signals.csv")
        t = np.asarray(table.column("t_s"))
        w = np.asarray(table.column("w_mps"))
        nz = np.asarray(table.column("nz_g"))
        after = t >= DOUBLET[0]
        settled = t >= DOUBLET[0] + 1.5  # 0.5 s after the doublet's end
        peak, residue = np.abs(w[after]).max(), np.abs(w[settled]).max()
        # an independent linear model of the same loop predicts both (noise-free)
        design = collective_design_model(aircraft, config)
        assert max(np.linalg.eigvals(design.a).real) < 0.0
        t_d, w_d = simulated_collective_doublet(design, w_index, DOUBLET, DURATION_S)
        assert np.allclose(t_d, t, atol=1e-9)
        assert peak == pytest.approx(np.abs(w_d[after]).max(), rel=0.02)
        assert residue == pytest.approx(np.abs(w_d[settled]).max(), abs=0.002)
        nz_rms = float(np.sqrt(np.mean((nz[after] - nz[t < DOUBLET[0]].mean()) ** 2)))
        figures[label] = (peak, residue, nz_rms)
    (peak_on, residue_on, nz_on), (peak_off, residue_off, nz_off) = (
        figures["with"],
        figures["without"],
    )
    # measured here: peak 0.257 against 0.533 m/s, residue 0.008 against 0.077 m/s
    assert peak_on < 0.55 * peak_off
    assert residue_on < 0.15 * residue_off
    assert nz_on < 0.8 * nz_off


def test_a_failed_accelerometer_is_outvoted_and_isolated_and_the_collective_flies_on(
    flown: dict[str, RunOutcome],
) -> None:
    outcome = flown["fault"]
    events = outcome.summary["events"]
    failed = [e for e in events if e["kind"] == "lane_failed"]
    assert [(e["lane"], e["signal"]) for e in failed] == [("B", "nz")]
    persistence = load_fcc_config(
        load_scenario(NAME).fcc, load_scenario(NAME).path, "triplex"
    ).redundancy.monitor.persistence
    assert failed[0]["t_s"] - ACCEL_FAULT_S <= (persistence + 1) * FCC_DT
    assert not [e for e in events if e["kind"] in ("passive_failure", "reversion_manual")]
    # the mid-value never used lane B's 1.5 g: collective and heave as without the fault
    clean = read_signals(flown["with"].folder / "signals.csv")
    faulty = read_signals(outcome.folder / "signals.csv")
    for column, noise in (("collective_deg", 0.01), ("w_mps", 0.002)):
        difference = np.asarray(faulty.column(column)) - np.asarray(clean.column(column))
        assert np.abs(difference).max() < noise, column


def test_the_nz_threshold_is_a_monitor_setting() -> None:
    scenario = load_scenario(NAME)
    fcc = dict(scenario.fcc, monitor={**scenario.fcc["monitor"], "nz_threshold_g": 0.35})
    config = load_fcc_config(fcc, scenario.path, scenario.architecture)
    assert config.redundancy.monitor.nz_threshold_g == 0.35
    with pytest.raises(FccConfigError, match="nz_threshold_g"):
        load_fcc_config(
            dict(fcc, monitor={"nz_threshold_g": -1.0}), scenario.path, scenario.architecture
        )
