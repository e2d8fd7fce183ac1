"""The shipped JSBSim F-16 scenarios: the SAS's damping, the large pull against the linearisation,
and lockstep repeatability on the nonlinear plant."""

from __future__ import annotations

import math
from pathlib import Path

import msgspec
import numpy as np
import pytest

from bench.recording import read_signals
from bench.runner.run import RunOptions, run_scenario
from bench.scenario.loader import load_scenario
from bench.scenario.model import RunMode
from plant.aircraft import Aircraft, ShortPeriodBook, load_aircraft
from plant.longitudinal import longitudinal_a_b
from plant.short_period import rate_damper_gearing_for_damping, short_period_coefficients


def _closed_loop_zeta(aircraft: Aircraft, gearing: float) -> float:
    """Short-period damping of the 4-state longitudinal model with the PCU (first-order lag)
    and ``eta = -G_q q`` in the loop."""
    assert aircraft.longitudinal is not None
    a, b = longitudinal_a_b(aircraft.mass, aircraft.trim, aircraft.longitudinal)
    tau = aircraft.actuators["eta"].tau_s
    closed = np.zeros((5, 5))
    closed[:4, :4], closed[:4, 4] = a, b[:, 0]
    closed[4, 2], closed[4, 4] = -gearing / tau, -1.0 / tau
    pair = max((ev for ev in np.linalg.eigvals(closed) if ev.imag > 1e-6), key=abs)
    return float(-pair.real / abs(pair))


def _gearing_with_pcu(aircraft: Aircraft, zeta: float, high: float) -> float:
    """The gearing that gives ``zeta`` with the PCU in the loop: bisection below ``high``
    (the seed's gearing, under which the damping rises with the gearing)."""
    low = 0.0
    for _ in range(60):
        middle = 0.5 * (low + high)
        low, high = (middle, high) if _closed_loop_zeta(aircraft, middle) < zeta else (low, middle)
    return 0.5 * (low + high)


def test_f16_pitch_sas_gearing_is_designed_from_the_linearisation() -> None:
    """The seed's design on the F-16's short period gives 0.318 deg per deg/s; with the PCU in
    the loop zeta = 0.7 takes 0.288, the scenario's gain."""
    scenario = load_scenario("f16_pitch_sas")
    aircraft = load_aircraft(scenario.aircraft)
    sp = short_period_coefficients(aircraft)
    seed_design = rate_damper_gearing_for_damping(ShortPeriodBook(sp.K, sp.T2_s, sp.A1, sp.A2), 0.7)
    assert seed_design.gearing == pytest.approx(0.318, abs=0.002)
    with_pcu = _gearing_with_pcu(aircraft, 0.7, seed_design.gearing)
    assert with_pcu == pytest.approx(0.288, abs=0.002)
    pitch = scenario.fcc.get("laws", {}).get("pitch", {})  # raw table of the scenario
    assert pitch["gain"] == pytest.approx(with_pcu, abs=0.002)


def test_f16_pitch_sas_damps_the_recorded_response(quick_options: RunOptions) -> None:
    """Measured from the recorded q: the bare F-16 (flown beside) at its linearisation's
    zeta 0.21 and wn 4.9 rad/s; with the SAS above the criterion's 0.5 (0.74 measured)."""
    scenario = load_scenario("f16_pitch_sas")
    outcome = run_scenario(scenario, quick_options)
    summary = outcome.summary
    assert summary["verdict"] == "pass", summary["criteria"]
    metrics = summary["comparison"]["metrics"]
    assert metrics["zeta_without_sas"] == pytest.approx(0.21, abs=0.02)
    assert metrics["wn_without_sas_rad_s"] == pytest.approx(4.9, abs=0.1)
    assert metrics["zeta_with_sas"] == pytest.approx(0.74, abs=0.05)


def test_the_large_pull_parts_from_the_linearisation(tmp_path: Path) -> None:
    """Same input, rig and seed on the JSBSim F-16 and on its linearised file: q within 3 % of
    its peak for the first 0.6 s of the pull, then more than 25 % apart by the end of it, and
    the nonlinear peak load factor at least 0.5 g lower."""
    tables = {}
    for name in ("f16_large_pull", "f16_large_pull_linear"):
        options = RunOptions(
            mode=RunMode.LOCKSTEP, out=tmp_path / name, zenoh=False, mavlink=False, report=False
        )
        outcome = run_scenario(load_scenario(name), options)
        assert outcome.summary["verdict"] == "pass"
        tables[name] = read_signals(outcome.folder / "signals.csv")
    nonlinear, linear = tables["f16_large_pull"], tables["f16_large_pull_linear"]
    t = nonlinear.column("t_s")
    assert np.array_equal(t, linear.column("t_s"))
    q_n, q_l = nonlinear.column("q_dps"), linear.column("q_dps")
    peak = float(np.max(np.abs(q_l)))
    early = (t >= 1.0) & (t <= 1.6)
    assert float(np.max(np.abs(q_n[early] - q_l[early]))) < 0.03 * peak
    late = (t >= 3.3) & (t <= 3.5)
    assert float(np.min(np.abs(q_n[late] - q_l[late]))) > 0.25 * peak
    assert np.max(linear.column("nz_g")) - np.max(nonlinear.column("nz_g")) > 0.5
    assert math.isclose(nonlinear.column("nz_g")[0], 1.0, abs_tol=0.005)


def test_two_lockstep_runs_on_the_jsbsim_plant_are_identical(
    tmp_path: Path, quick_options: RunOptions
) -> None:
    scenario = load_scenario("f16_pitch_sas")
    texts = []
    for index in range(2):
        options = msgspec.structs.replace(
            quick_options, duration_s=3.0, out=tmp_path / f"run{index}", mavlink_url=None
        )
        options = msgspec.structs.replace(options, mavlink=False)
        outcome = run_scenario(
            msgspec.structs.replace(scenario, compare_without_sas=False), options
        )
        texts.append((outcome.folder / "signals.csv").read_bytes())
    assert texts[0] == texts[1]
