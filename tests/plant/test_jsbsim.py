"""The JSBSim F-16: trim, truth in the bench's units and signs, bypassed FCS, linearisation."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from bench.cli import main
from plant.aircraft import Aircraft, load_aircraft
from plant.aircraft_plant import AircraftPlant
from plant.jsbsim_fdm import open_trimmed
from plant.jsbsim_linear import LATERAL, LONGITUDINAL, linearisation_modes
from plant.jsbsim_plant import JsbsimPlant
from plant.modes import aircraft_modes
from plant.state import GRAVITY_M_S2, Surfaces

DT_S = 0.001


@pytest.fixture(scope="module")
def f16() -> Aircraft:
    return load_aircraft("f16_jsbsim")


def test_trim_holds_steady_for_10_s_with_fixed_controls(f16: Aircraft) -> None:
    """Body rates stay below 0.02 deg/s, the specific force within 0.005 g of its trimmed
    value and the body velocity within 0.1 m/s for 10 s at 1 kHz with the surfaces held at
    trim (measured: 0.007 deg/s, 0.002 g, 0.023 m/s, from the trim's own tolerances)."""
    plant = JsbsimPlant(f16, DT_S)
    start = plant.state
    worst_rate = worst_force = worst_speed = 0.0
    for _ in range(10_000):
        plant.advance(DT_S, Surfaces())
        s = plant.state
        worst_rate = max(worst_rate, abs(s.p), abs(s.q), abs(s.r))
        force = max(abs(s.ax - start.ax), abs(s.ay - start.ay), abs(s.az - start.az))
        worst_force = max(worst_force, force)
        worst_speed = max(worst_speed, abs(s.u), abs(s.w), abs(s.v))
    assert s.t_s == pytest.approx(10.0, abs=1e-9)
    assert math.degrees(worst_rate) < 0.02
    assert worst_force / GRAVITY_M_S2 < 0.005
    assert worst_speed < 0.1


def test_level_flight_truth_is_in_the_bench_units_and_signs(f16: Aircraft) -> None:
    """Level flight reads about -1 g on the normal axis (JSBSim's own gravity at 3 km over
    the equator is 0.4 % below standard), ax = g sin(theta), alpha = theta."""
    s = JsbsimPlant(f16, DT_S).state
    assert s.nz_g == pytest.approx(1.0, abs=0.005)
    assert s.az < 0.0
    assert s.ax == pytest.approx(-s.az * math.tan(s.theta), rel=1e-3)
    assert s.alpha == pytest.approx(s.theta, abs=1e-6)
    assert math.degrees(s.alpha) == pytest.approx(1.222, abs=0.01)
    assert f16.trim.U0_m_s == pytest.approx(200.0 * math.cos(s.alpha), rel=1e-4)


def test_surface_signs_follow_the_bench(f16: Aircraft) -> None:
    """Positive eta pitches nose up, positive xi rolls right, positive zeta yaws nose right."""
    for surfaces, rate in ((Surfaces(eta_rad=0.02), "q"), (Surfaces(xi_rad=0.02), "p")):
        plant = JsbsimPlant(f16, DT_S)
        for _ in range(200):
            plant.advance(DT_S, surfaces)
        assert getattr(plant.state, rate) > 0.002, rate
    plant = JsbsimPlant(f16, DT_S)
    for _ in range(200):
        plant.advance(DT_S, Surfaces(zeta_rad=0.02))
    assert plant.state.r > 0.0005
    assert plant.state.beta < 0.0  # the nose yaws right of the wind: wind from the left


def test_the_models_own_fcs_does_not_move_the_surfaces(f16: Aircraft) -> None:
    """The F-16's roll-rate and yaw PIDs would deflect aileron and rudder against a roll
    rate; bypassed, the model's surface properties stay where the bench puts them."""
    plant = JsbsimPlant(f16, DT_S)
    trim = f16.jsbsim.linearisation.trim_positions if f16.jsbsim else {}
    plant.reset({"p": 0.3, "r": 0.05})
    for _ in range(300):
        plant.advance(DT_S, Surfaces(eta_rad=0.01))
    assert plant.model_property("fcs/aileron-pos-rad") == trim["fcs/aileron-pos-rad"]
    assert plant.model_property("fcs/rudder-pos-rad") == trim["fcs/rudder-pos-rad"]
    assert plant.model_property("fcs/elevator-pos-rad") == pytest.approx(
        trim["fcs/elevator-pos-rad"] - 0.01, abs=1e-15
    )
    # the model's own roll channel is still computing a command (so it is bypassed, not idle)
    assert abs(plant.model_property("fcs/roll-rate-command")) > 0.01


def test_two_runs_are_bit_identical(f16: Aircraft) -> None:
    runs = []
    for _ in range(2):
        plant = JsbsimPlant(f16, DT_S)
        trace = []
        for k in range(2000):
            plant.advance(DT_S, Surfaces(eta_rad=0.03 if k < 500 else 0.0, xi_rad=0.01))
            trace.append((plant.state.q, plant.state.p, plant.state.nz_g))
        runs.append(trace)
    assert runs[0] == runs[1]


def test_jacobian_matches_jsbsims_own_fglinearization(f16: Aircraft) -> None:
    """JSBSim's FGLinearization of the same bypassed, trimmed model (its states Vt alpha
    theta q | beta phi p r, altitude left out) has the same eigenvalues within 1 %."""
    import jsbsim

    assert f16.jsbsim is not None
    model = open_trimmed(f16.jsbsim.spec, f16.source_path, DT_S)
    theirs = jsbsim.FGLinearization(model.fdm)
    names = list(theirs.x_names)
    a = np.asarray(theirs.system_matrix)
    ours = f16.jsbsim.linearisation.a
    for block, their_states in (
        (LONGITUDINAL, ["Vt", "Alpha", "Theta", "Q"]),
        (LATERAL, ["Beta", "Phi", "P", "R"]),
    ):
        index = [names.index(n) for n in their_states]
        expected = np.sort_complex(np.linalg.eigvals(a[np.ix_(index, index)]))
        got = np.sort_complex(np.linalg.eigvals(ours[block, block]))
        for e, g in zip(expected, got, strict=True):
            assert abs(g - e) <= 0.01 * abs(e), (block, expected, got)


def _modes_json(capsys: pytest.CaptureFixture[str], aircraft: str) -> dict[str, object]:
    assert main(["modes", aircraft, "--json"]) == 0
    result: dict[str, object] = json.loads(capsys.readouterr().out)
    return result


def _eigenvalues(modes: object) -> list[complex]:
    assert isinstance(modes, list)
    return [complex(re, im) for m in modes for re, im in m["eigenvalues"]]


def test_modes_command_gives_the_linearisations_eigenvalues(
    f16: Aircraft, capsys: pytest.CaptureFixture[str]
) -> None:
    out = _modes_json(capsys, "f16_jsbsim")
    assert f16.jsbsim is not None
    a = f16.jsbsim.linearisation.a
    expected = np.concatenate(
        [np.linalg.eigvals(a[LONGITUDINAL, LONGITUDINAL]), np.linalg.eigvals(a[LATERAL, LATERAL])]
    )
    got = _eigenvalues(out["modes"])
    assert len(got) == 8
    for ev in expected:
        assert min(abs(ev - g) for g in got) < 1e-9 * max(1.0, abs(ev))
    names = [m["name"] for m in out["modes"]]  # type: ignore[attr-defined]
    assert names == ["short_period", "phugoid", "roll_subsidence", "dutch_roll", "spiral"]
    # the F-16 at 3 km, Mach 0.61: a well-damped, slow short period (relaxed stability)
    sp = out["modes"][0]  # type: ignore[index]
    assert sp["wn_rad_s"] == pytest.approx(1.20, abs=0.02)
    assert sp["zeta"] == pytest.approx(0.87, abs=0.02)


def test_linearize_round_trip_gives_the_same_modes_within_1_percent(
    f16: Aircraft, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "f16_linear.toml"
    assert main(["linearize", "f16_jsbsim", "--out", str(out)]) == 0
    capsys.readouterr()
    linear = load_aircraft(out)
    assert linear.jsbsim is None and linear.longitudinal is not None
    assert f16.jsbsim is not None
    for theirs, ours in zip(
        aircraft_modes(linear), linearisation_modes(f16.jsbsim.linearisation), strict=True
    ):
        assert theirs.name == ours.name
        for a, b in zip(theirs.eigenvalues, ours.eigenvalues, strict=True):
            assert abs(a - b) <= 0.01 * abs(b), (ours.name, a, b)
    via_cli = _modes_json(capsys, str(out))
    direct = _modes_json(capsys, "f16_jsbsim")
    for a, b in zip(_eigenvalues(via_cli["modes"]), _eigenvalues(direct["modes"]), strict=True):
        assert abs(a - b) <= 0.01 * abs(b)


def _doublet_rms(f16: Aircraft, amplitude_deg: float) -> float:
    """RMS of q(JSBSim) - q(linearised) over 4 s of a 1 s elevator doublet, over q's peak."""
    nonlinear, linear = JsbsimPlant(f16, DT_S), AircraftPlant(f16, DT_S)
    amplitude = math.radians(amplitude_deg)
    diffs, peak = [], 0.0
    for k in range(4000):
        t = k * DT_S
        eta = amplitude if t < 0.5 else (-amplitude if t < 1.0 else 0.0)
        nonlinear.advance(DT_S, Surfaces(eta_rad=eta))
        linear.advance(DT_S, Surfaces(eta_rad=eta))
        diffs.append(nonlinear.state.q - linear.state.q)
        peak = max(peak, abs(linear.state.q))
    return float(np.sqrt(np.mean(np.square(diffs)))) / peak


def test_small_doublet_agrees_with_the_linearisation_large_one_does_not(f16: Aircraft) -> None:
    """1 deg: q within 1.5 % RMS of its peak; 10 deg (about 40 deg/s of pitch rate, alpha
    past 10 deg): more than 10 % apart."""
    assert _doublet_rms(f16, 1.0) < 0.015
    assert _doublet_rms(f16, 10.0) > 0.10


BASE = (
    Path(__file__).resolve().parents[2] / "configs" / "aircraft" / "f16_jsbsim.toml"
).read_text()


@pytest.mark.parametrize(
    ("old", "new", "key"),
    [
        ('model = "f16"', 'model = "f17"', "jsbsim.model"),
        ('model = "f16"', 'model = "./no/such_folder"', "jsbsim.model"),
        ('"fcs/elevator-pos-rad"', '"fcs/elevator-pos-radd"', "surfaces.eta.property"),
        ('"fcs/aileron-pos-rad"', '"fcs/elevator-pos-rad"', "surfaces.xi.property"),
        ('"fcs/rudder-pos-rad"', '"velocities/mach"', "surfaces.zeta.property"),
        ('"gear/gear-pos-norm" = 0', '"gear/no-such" = 0', 'jsbsim.set."gear/no-such"'),
        ("sign = -1\n[surfaces.xi]", "sign = 2\n[surfaces.xi]", "surfaces.eta.sign"),
        ("tas_m_s = 200.0", "tas_m_s = 200.0\nmach = 0.6", "condition.tas_m_s"),
        ("altitude_m = 3048.0", "altitude_m = 60000.0", "condition.altitude_m"),
        (
            "altitude_m = 3048.0\ntas_m_s = 200.0",
            "altitude_m = 12000.0\ntas_m_s = 40.0",
            "condition",
        ),
        ("[actuators.zeta]\ntau_s = 0.05", "[actuators.zeta]\ntau_s = -1", "actuators.zeta.tau_s"),
        ('model = "f16"', 'model = "f16"\ncolour = 1', "jsbsim.colour"),
    ],
)
def test_bad_jsbsim_configuration_exits_2_naming_the_key(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], old: str, new: str, key: str
) -> None:
    assert old in BASE
    path = tmp_path / "bad.toml"
    path.write_text(BASE.replace(old, new, 1))
    assert main(["modes", str(path)]) == 2
    err = capsys.readouterr().err
    assert f"{path}: {key}:" in err, err


def test_a_failed_trim_gives_jsbsims_reason(tmp_path: Path) -> None:
    path = tmp_path / "slow.toml"
    path.write_text(BASE.replace("tas_m_s = 200.0", "tas_m_s = 40.0").replace("3048.0", "12000.0"))
    with pytest.raises(Exception, match=r"condition: JSBSim's trim failed: .*Failed"):
        load_aircraft(path)


def test_a_users_own_aircraft_folder_is_flown(tmp_path: Path) -> None:
    """``model`` as a folder path: a copy of the shipped F-16 under another name trims the same."""
    import shutil

    import jsbsim

    source = Path(jsbsim.get_default_root_dir()) / "aircraft" / "f16"
    folder = tmp_path / "models" / "myjet"
    shutil.copytree(source, folder)
    (folder / "f16.xml").rename(folder / "myjet.xml")
    path = tmp_path / "myjet.toml"
    path.write_text(BASE.replace('model = "f16"', 'model = "models/myjet"'))
    mine = load_aircraft(path)
    assert mine.jsbsim is not None and mine.jsbsim.spec.model == "myjet"
    assert mine.trim.U0_m_s == pytest.approx(load_aircraft("f16_jsbsim").trim.U0_m_s, rel=1e-9)


def test_the_shipped_linearised_f16_is_what_linearize_writes_now(f16: Aircraft) -> None:
    """configs/aircraft/f16_jsbsim_linear.toml (flown by f16_large_pull_linear) is current;
    to regenerate it: `hilbench linearize f16_jsbsim --out configs/aircraft/f16_jsbsim_linear.toml`
    """
    shipped = load_aircraft("f16_jsbsim_linear")
    assert shipped.jsbsim is None
    for part in ("mass", "trim", "longitudinal", "lateral"):
        ours, theirs = getattr(f16, part), getattr(shipped, part)
        for name in ours.__struct_fields__:
            a, b = getattr(ours, name), getattr(theirs, name)
            assert b == pytest.approx(a, rel=1e-6, abs=1e-9), (part, name)
    assert shipped.actuators == f16.actuators


def test_linearize_writes_to_stdout_and_refuses_a_linear_aircraft(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["linearize", "f16_jsbsim"]) == 0
    text = capsys.readouterr().out
    path = tmp_path / "from_stdout.toml"
    path.write_text(text)
    assert load_aircraft(path).name == "f16_jsbsim_linear"
    assert main(["linearize", "combat_seed"]) == 2
    assert "not a JSBSim aircraft file" in capsys.readouterr().err
    assert main(["linearize", "f16_jsbsim", "--out", str(tmp_path)]) == 2
    assert "--out is a folder" in capsys.readouterr().err


C172 = """
name = "c172p_jsbsim"
[jsbsim]
model = "c172p"
[jsbsim.set]
"propulsion/set-running" = -1
[condition]
altitude_m = 1500.0
tas_m_s = 55.0
[surfaces.eta]
property = "fcs/elevator-pos-rad"
sign = -1
[surfaces.xi]
property = "fcs/left-aileron-pos-rad"
sign = 1
[surfaces.zeta]
property = "fcs/rudder-pos-rad"
sign = -1
[actuators.eta]
tau_s = 0.05
limit_deg = 20.0
rate_limit_dps = 60.0
[actuators.xi]
tau_s = 0.05
limit_deg = 15.0
rate_limit_dps = 60.0
[actuators.zeta]
tau_s = 0.05
limit_deg = 15.0
rate_limit_dps = 60.0
"""


def test_another_shipped_model_flies_through_the_same_file_kind(tmp_path: Path) -> None:
    """JSBSim's Cessna 172P (its aerodynamics read the left aileron for roll): it trims, its
    derivatives come out in the bench's signs, and its short period is the light aircraft's
    (wn about 7 rad/s, zeta about 0.6)."""
    path = tmp_path / "c172p.toml"
    path.write_text(C172)
    c172 = load_aircraft(path)
    assert c172.longitudinal is not None and c172.jsbsim is not None
    assert c172.longitudinal.Meta > 0 and c172.longitudinal.Mw < 0 and c172.longitudinal.Mq < 0
    assert c172.lateral.Lxi > 0 and c172.lateral.Nzeta > 0
    assert c172.lateral.Nv > 0 and c172.lateral.Lv < 0 and c172.lateral.Lp < 0
    short = linearisation_modes(c172.jsbsim.linearisation)[0]
    assert short.wn_rad_s == pytest.approx(6.94, abs=0.1)
    assert short.zeta == pytest.approx(0.60, abs=0.02)
    plant = JsbsimPlant(c172, DT_S)
    for _ in range(2000):
        plant.advance(DT_S, Surfaces())
    assert math.degrees(max(abs(plant.state.p), abs(plant.state.q), abs(plant.state.r))) < 0.05
