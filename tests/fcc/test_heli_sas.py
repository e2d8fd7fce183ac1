"""The helicopter SAS: its laws alone, its notches as discretised, and the shipped hover
scenarios flown in lockstep (the damping, the harmonics in the commands, the transients).
"""

from __future__ import annotations

import math
import socket
from collections.abc import Callable
from pathlib import Path

import msgspec
import numpy as np
import pytest
from heli_design import design_model, pitch_mode, simulated_doublet_fit, zeta_of

from bench.errors import FccConfigError
from bench.fcc.config import FccConfig, NotchConfig, load_fcc_config
from bench.fcc.filters import DiscreteFilter, notch_filter
from bench.fcc.heli_config import HeliPitchConfig, HeliRollConfig, HeliSasConfig
from bench.fcc.heli_filters import ScalarFilter, first_order_lag, phase_advance, washout
from bench.fcc.heli_sas import HelicopterSas, two_slope
from bench.recording import read_signals
from bench.runner.damping import measure_mode
from bench.runner.rotor_harmonics import COMMAND_COLUMNS, harmonic_amplitude
from bench.runner.run import RunOptions, RunOutcome, run_scenario
from bench.scenario.loader import load_scenario
from bench.scenario.model import RunMode
from plant.aircraft import load_aircraft
from plant.state import Surfaces
from plant.state_space_modes import state_space_modes

FCC_DT = 1.0 / 200.0
DEG = math.radians(1.0)


def _fcc(name: str) -> FccConfig:
    scenario = load_scenario(name)
    return load_fcc_config(scenario.fcc, scenario.path, scenario.architecture)


def _heli(name: str) -> HeliSasConfig:
    config = _fcc(name).laws.helicopter
    assert config is not None
    return config


@pytest.fixture
def quick_options(tmp_path: Path) -> RunOptions:
    """Lockstep, zenoh off, MAVLink to a free loopback UDP port, no report."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    return RunOptions(
        out=tmp_path / "run", mavlink_url=f"udpout:127.0.0.1:{port}", zenoh=False, report=False
    )


def _fly(name: str, options: RunOptions, out: str) -> RunOutcome:
    scenario = load_scenario(name)
    run = msgspec.structs.replace(options, mode=RunMode.LOCKSTEP, out=options.out.parent / out)
    return run_scenario(scenario, run)


# --- the laws alone ---------------------------------------------------------------------


def test_two_slope_gearing_is_steeper_inside_and_held_beyond() -> None:
    inner, hold = 5 * DEG, 18 * DEG
    assert two_slope(2 * DEG, inner, hold, 0.4, 0.1) == pytest.approx(0.8 * DEG)
    assert two_slope(-10 * DEG, inner, hold, 0.4, 0.1) == pytest.approx(-(2.0 + 0.5) * DEG)
    held = two_slope(18 * DEG, inner, hold, 0.4, 0.1)
    assert two_slope(40 * DEG, inner, hold, 0.4, 0.1) == pytest.approx(held)
    assert held == pytest.approx((2.0 + 1.3) * DEG)


def _sas(pitch: HeliPitchConfig | None = None, roll: HeliRollConfig | None = None) -> HelicopterSas:
    config = HeliSasConfig(pitch=pitch or HeliPitchConfig(), roll=roll or HeliRollConfig())
    return HelicopterSas(config, FCC_DT)


def test_the_trim_input_sets_the_actuator_null() -> None:
    sas = _sas(HeliPitchConfig(trim_rad=0.5 * DEG, authority_rad=3 * DEG))
    for _ in range(50):  # attitude at its datum, no rates: only the null remains
        out = sas.update((0.0, 0.0, 0.0), 0.06, -0.05, 0.0, Surfaces())
    assert out.sas.eta_rad == pytest.approx(0.5 * DEG)
    assert out.sas.xi_rad == 0.0 and out.sas.zeta_rad == 0.0


def test_stick_cancellation_leaves_the_sas_quiet_when_the_attitude_follows_the_stick() -> None:
    pitch = HeliPitchConfig(stick_gain=2.0, stick_lag_s=0.3)
    sas = _sas(pitch)
    theta0 = 0.06
    sas.update((0.0, 0.0, 0.0), theta0, 0.0, 0.0, Surfaces())
    stick = Surfaces(eta_rad=1.0 * DEG)
    first = sas.update((0.0, 0.0, 0.0), theta0, 0.0, 0.0, stick)
    for _ in range(2400):  # 12 s = 40 lags: the datum has moved by stick_gain x stick
        out = sas.update((0.0, 0.0, 0.0), theta0 + 2.0 * DEG, 0.0, 0.0, stick)
    assert abs(out.sas.eta_rad) < 1e-6 * DEG
    assert out.surfaces.eta_rad == pytest.approx(1.0 * DEG)  # the pilot's cyclic, untouched
    assert first.sas.eta_rad == pytest.approx(0.0, abs=0.02 * DEG)  # lagged, not a jump


def test_roll_holds_up_to_the_hold_angle_and_washes_out_the_rest() -> None:
    roll = HeliRollConfig(attitude_gain=0.1, hold_rad=7 * DEG, washout_s=2.0, rate_gain_s=0.0)
    sas = _sas(roll=roll)
    sas.update((0.0, 0.0, 0.0), 0.0, 0.0, 0.0, Surfaces())
    outputs = [
        sas.update((0.0, 0.0, 0.0), 0.0, 20 * DEG, 0.0, Surfaces()).sas.xi_rad
        for _ in range(4000)  # 20 s, ten washout time constants
    ]
    # at once the whole 20 deg of bank is opposed (clipped at the 2 deg authority) ...
    assert outputs[0] == pytest.approx(-2.0 * DEG)
    # ... in the steady state only the 7 deg held part: 0.7 deg, inside the authority
    assert outputs[-1] == pytest.approx(-0.7 * DEG, rel=1e-3)


def test_bad_helicopter_settings_name_the_key(tmp_path: Path) -> None:
    scenario = load_scenario("heli_hover_attitude_hold")
    fcc = dict(scenario.fcc)
    laws = dict(fcc["laws"])
    heli = dict(laws["helicopter"])
    heli["pitch"] = {**heli["pitch"], "inner_deg": 20.0}
    laws["helicopter"] = heli
    fcc["laws"] = laws
    with pytest.raises(FccConfigError, match="inner_deg < hold_deg"):
        load_fcc_config(fcc, scenario.path, scenario.architecture)
    heli["roll"] = {**heli["roll"], "gain": 1.0}
    heli["pitch"] = dict(laws["helicopter"]["pitch"], inner_deg=5.0)
    with pytest.raises(FccConfigError, match=r"laws\.helicopter\.roll\.gain"):
        load_fcc_config(fcc, scenario.path, scenario.architecture)


# --- the notches as discretised --------------------------------------------------------


def test_each_notch_removes_at_least_20_db_at_its_harmonic_once_discretised() -> None:
    config = _heli("heli_rotor_notches_on")
    harmonics = [n.freq_rad_s for n in config.notches]
    assert [w / (2 * math.pi) for w in harmonics] == pytest.approx([22.6667, 45.3333])
    sas = HelicopterSas(config, FCC_DT)
    for path, chain in sas.filters().items():
        if path == "roll_advance":
            continue
        for notch, w in zip(chain, harmonics, strict=False):
            gain_db = 20 * math.log10(abs(notch.response_at(w)))
            assert gain_db <= -20.0, (path, w, gain_db)
            assert gain_db == pytest.approx(-30.0, abs=0.01)  # Tustin prewarped: exact there
        # the whole chain at each harmonic, and what it costs at the SAS crossover
        for w in harmonics:
            total = np.prod([f.response_at(w) for f in chain])
            assert 20 * math.log10(abs(total)) <= -20.0
        crossover = 3.0  # rad/s, the pitch attitude loop's (design ~3.1 rad/s)
        total = np.prod([f.response_at(crossover) for f in chain])
        assert abs(20 * math.log10(abs(total))) < 0.1
        assert -3.0 < math.degrees(np.angle(total)) <= 0.0


def test_the_harmonics_in_the_measured_commands_drop_by_20_db_with_the_notches(
    quick_options: RunOptions,
) -> None:
    amplitudes: dict[str, dict[tuple[str, float], float]] = {}
    for name in ("heli_rotor_notches_on", "heli_rotor_notches_off"):
        outcome = _fly(name, quick_options, name)
        assert outcome.summary["verdict"] == "pass"
        # the summary (and the report) carry the discretised filters' responses
        paths = outcome.summary["filters"]["paths"]
        for label in ("harmonic 1", "harmonic 2"):
            gain = paths["q"][label]["gain_db"]
            assert gain <= -20.0 if name.endswith("_on") else gain == 0.0
        table = read_signals(outcome.folder / "signals.csv")
        t = np.asarray(table.column("t_s"))
        keep = t >= 4.0  # after the doublet (2-3 s)
        rotor = load_scenario(name).ahrs.rotor
        assert rotor is not None
        amplitudes[name] = {
            (column, f): harmonic_amplitude(t[keep], np.asarray(table.column(column))[keep], f)
            for column in COMMAND_COLUMNS
            for f in rotor.frequencies_hz()
        }
    for key, off in amplitudes["heli_rotor_notches_off"].items():
        on = amplitudes["heli_rotor_notches_on"][key]
        assert off > 0.002, key  # without notches the harmonic is there
        assert 20 * math.log10(off / on) >= 20.0, (key, on, off)


# --- the hover closed loop ---------------------------------------------------------------


def test_hover_sas_is_stable_with_the_damping_it_was_designed_for(
    quick_options: RunOptions,
) -> None:
    name = "heli_hover_attitude_hold"
    design = design_model(load_aircraft("westland_lynx_hover"), _heli(name))
    assert max(np.linalg.eigvals(design.a).real) < 0.0  # every mode stable
    designed = pitch_mode(design)
    assert zeta_of(designed) == pytest.approx(0.52, abs=0.01)
    assert abs(designed) == pytest.approx(3.11, abs=0.01)
    # the design loop flown through the same doublet and fitted the verdict's way
    expected = simulated_doublet_fit(design, 2.0, 0.5, DEG, (3.5, 6.5), 12.0)
    assert expected is not None
    outcome = _fly(name, quick_options, name)
    assert outcome.summary["verdict"] == "pass"
    measured = outcome.summary["comparison"]["metrics"]
    assert measured["zeta_with_sas"] == pytest.approx(expected.zeta, abs=0.01)
    assert measured["wn_with_sas_rad_s"] == pytest.approx(expected.wn_rad_s, rel=0.02)
    assert measured["zeta_without_sas"] is None or measured["zeta_without_sas"] < 0.0


def test_without_sas_the_recorded_response_grows_like_the_unstable_mode(
    quick_options: RunOptions,
) -> None:
    name = "heli_hover_no_sas"
    outcome = _fly(name, quick_options, name)
    assert outcome.summary["verdict"] == "pass"
    table = read_signals(outcome.folder / "signals.csv")
    fit = measure_mode(
        np.asarray(table.column("t_s")), np.asarray(table.column("q_dps")), 4.0, 11.0
    )
    assert fit is not None
    modes = state_space_modes(load_aircraft("westland_lynx_hover").state_space)  # type: ignore[arg-type]
    unstable = next(m.mode for m in modes if not m.mode.stable)
    assert unstable.zeta is not None and unstable.wn_rad_s is not None
    assert fit.zeta == pytest.approx(unstable.zeta, abs=0.03)
    assert fit.wn_rad_s == pytest.approx(unstable.wn_rad_s, rel=0.03)


def test_the_simplex_disengagement_transient_stays_within_its_authority(
    quick_options: RunOptions,
) -> None:
    name = "heli_simplex_disengage"
    authority_deg = math.degrees(_heli(name).pitch.authority_rad)
    outcome = _fly(name, quick_options, name)
    assert outcome.summary["verdict"] == "pass"
    (record, *_) = [t for t in outcome.summary["transients"] if t["event"] == "lane_failed"]
    # the hard-over ran the SAS to its limit, and taking it out moved the cyclic by no more
    assert 0.95 * authority_deg <= record["peak_delta_surface_deg"] <= authority_deg
    table = read_signals(outcome.folder / "signals.csv")
    t = np.asarray(table.column("t_s"))
    before = np.asarray(table.column("eta_cmd_deg"))[(t > 4.6) & (t < 5.0)]
    assert np.allclose(before, -authority_deg)  # the SAS part held at its authority


def test_the_phase_advance_gives_its_lead_at_its_centre_once_discretised() -> None:
    lead, lag = 0.2, 0.05
    advance = phase_advance(lead, lag, FCC_DT)
    centre = (lead * lag) ** -0.5  # 10 rad/s
    ratio = lead / lag
    expected = math.degrees(math.asin((ratio - 1) / (ratio + 1)))  # 36.9 deg
    response = advance.response_at(centre)
    assert math.degrees(np.angle(response)) == pytest.approx(expected, abs=1e-6)
    assert abs(response) == pytest.approx(math.sqrt(ratio), rel=1e-9)
    assert abs(advance.response_at(1e-4)) == pytest.approx(1.0, abs=1e-6)  # unity at DC


@pytest.mark.parametrize(
    "design",
    [
        lambda: notch_filter(NotchConfig(2 * math.pi * 22.0, 2 * math.pi * 4.0, 0.03), FCC_DT, "n"),
        lambda: first_order_lag(0.3, FCC_DT),
        lambda: washout(2.0, FCC_DT),
        lambda: phase_advance(0.2, 0.05, FCC_DT),
    ],
)
def test_the_scalar_stepping_is_the_matrix_filter(design: Callable[[], DiscreteFilter]) -> None:
    reference, fast = design(), ScalarFilter(design())
    reference.reset(0.3)
    fast.reset(0.3)
    inputs = np.random.default_rng(5).standard_normal(500)
    got = [fast.update(float(u)) for u in inputs]
    want = [reference.update(float(u)) for u in inputs]
    assert np.allclose(got, want, rtol=1e-12, atol=1e-15)


def test_helicopter_lockstep_runs_repeat_bit_for_bit(tmp_path: Path) -> None:
    scenario = load_scenario("heli_rotor_notches_on")
    texts = []
    for index in range(2):
        options = RunOptions(
            mode=RunMode.LOCKSTEP,
            duration_s=3.0,
            out=tmp_path / f"run{index}",
            zenoh=False,
            mavlink=False,
            report=False,
        )
        texts.append((run_scenario(scenario, options).folder / "signals.csv").read_bytes())
    assert texts[0] == texts[1]


def test_a_harmonic_criterion_without_a_rotor_or_a_window_fails_saying_why(
    tmp_path: Path, quick_options: RunOptions
) -> None:
    source = load_scenario("heli_rotor_notches_on").path.read_text()
    no_rotor = source[: source.index("[ahrs.rotor]")] + source[source.index("[fcc.laws.") :]
    for name, text, words in (
        ("no_rotor", no_rotor, "no [ahrs.rotor]"),
        ("short", source.replace("duration_s = 8.0", "duration_s = 3.5"), "ended too soon"),
    ):
        path = tmp_path / f"{name}.toml"
        path.write_text(text)
        options = msgspec.structs.replace(quick_options, out=tmp_path / name)
        outcome = run_scenario(load_scenario(path), options)
        (criterion,) = [
            c for c in outcome.summary["criteria"] if c["name"] == "max_rotor_harmonic_cmd_deg"
        ]
        assert outcome.summary["verdict"] == "fail"
        assert criterion["value"] is None and words in criterion["note"]
