"""Aircraft TOML loading: the shipped files, each error class, and ``hilbench modes``."""

from __future__ import annotations

import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from bench.cli import main
from bench.paths import configs_dir
from plant.aircraft import load_aircraft
from plant.errors import AircraftConfigError

SEED = configs_dir() / "aircraft" / "combat_seed.toml"


def test_shipped_aircraft_load_and_convert_degrees_once() -> None:
    for path in sorted((configs_dir() / "aircraft").glob("*.toml")):
        aircraft = load_aircraft(path)
        assert aircraft.name == path.stem
        # a helicopter (its state-space file maps a collective) has the fourth PCU
        expected = {"eta", "xi", "zeta"} | ({"collective"} if aircraft.state_space else set())
        assert set(aircraft.actuators) == expected
        assert aircraft.has_collective == (aircraft.state_space is not None)
    seed = load_aircraft("combat_seed")
    assert seed.actuators["eta"].limit_rad == pytest.approx(math.radians(25.0))
    assert seed.actuators["eta"].rate_limit_rad_s == pytest.approx(math.radians(60.0))
    assert seed.source_path == SEED


def _write(tmp_path: Path, old: str, new: str) -> Path:
    text = SEED.read_text()
    line = f"\n{old}\n"  # a whole line, not a mention in a comment
    assert line in text
    path = tmp_path / "bad.toml"
    path.write_text(text.replace(line, f"\n{new}\n", 1))
    return path


@pytest.mark.parametrize(
    ("old", "new", "key", "problem"),
    [
        ("Xu = -245.166", "Xu = -245.166\nXuu = 1.0", "longitudinal.Xuu", "unknown key"),
        ("Lp = -2.4e5", 'Lp = "fast"', "lateral.Lp", "expected a number"),
        ("Nv = 6783.0", "Nv = nan", "lateral.Nv", "finite"),
        ("Iy_kgm2 = 6.0e5", "", "mass.Iy_kgm2", "missing"),
        ("[mass]", "[mass_properties]", "mass_properties", "unknown key"),
        ("tau_s = 0.1", "tau_s = true", "actuators.eta.tau_s", "expected a number"),
        ("theta0_deg = 0.0", "theta0_deg = inf", "trim.theta0_deg", "finite"),
    ],
)
def test_bad_config_names_file_and_key(
    tmp_path: Path, old: str, new: str, key: str, problem: str
) -> None:
    path = _write(tmp_path, old, new)
    with pytest.raises(AircraftConfigError) as raised:
        load_aircraft(path)
    message = str(raised.value)
    assert str(path) in message and key in message and problem in message
    assert raised.value.key == key


def test_missing_mass_table(tmp_path: Path) -> None:
    text = SEED.read_text()
    start, end = text.index("[mass]"), text.index("[trim]")
    path = tmp_path / "nomass.toml"
    path.write_text(text[:start] + text[end:])
    with pytest.raises(AircraftConfigError, match=r"nomass\.toml: mass: missing"):
        load_aircraft(path)


def test_unreadable_toml(tmp_path: Path) -> None:
    path = tmp_path / "broken.toml"
    path.write_text("name = \n[mass\n")
    with pytest.raises(AircraftConfigError, match=r"broken\.toml: <file>: invalid TOML"):
        load_aircraft(path)
    with pytest.raises(AircraftConfigError, match=r"absent\.toml: <file>: file not found"):
        load_aircraft(tmp_path / "absent.toml")


def test_an_unknown_aircraft_name_lists_the_ones_there(tmp_path: Path) -> None:
    (tmp_path / "alpha.toml").write_text("")
    (tmp_path / "beta.toml").write_text("")
    expected = r"no aircraft 'gamma' in .*\(there: alpha, beta;"
    with pytest.raises(AircraftConfigError, match=expected):
        load_aircraft("gamma", tmp_path)


def test_modes_json_via_main(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["modes", "combat_seed", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["aircraft"] == "combat_seed"
    names = [m["name"] for m in out["modes"]]
    assert names == ["short_period", "phugoid", "roll_subsidence", "dutch_roll", "spiral"]
    for mode in out["modes"]:
        assert {"eigenvalues", "wn_rad_s", "zeta", "period_s", "time_constant_s"} <= set(mode)
    assert out["short_period_tf"]["A1"] == pytest.approx(3.35, abs=0.01)
    assert set(out["short_period_tf"]) == {"K", "T2_s", "A1", "A2"}


def test_modes_table_and_bad_file_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["modes", str(configs_dir() / "aircraft" / "combat_book.toml")]) == 0
    assert "dutch_roll" in capsys.readouterr().out
    bad = _write(tmp_path, "Lp = -2.4e5", "Lp = []")
    assert main(["modes", str(bad)]) == 2
    assert "lateral.Lp" in capsys.readouterr().err


def test_modes_console_script_subprocess(tmp_path: Path) -> None:
    script = shutil.which("hilbench", path=str(Path(sys.executable).parent))
    assert script is not None
    done = subprocess.run(
        [script, "modes", "combat_seed", "--json"], capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["aircraft"] == "combat_seed"
    bad = _write(tmp_path, "m_kg = 25000.0", "m_kg = -1.0")
    done = subprocess.run([script, "modes", str(bad)], capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and "mass.m_kg" in done.stderr


def test_a_bare_airframe_is_enough_for_modes_but_a_run_asks_for_its_actuators(
    tmp_path: Path,
) -> None:
    text = (configs_dir() / "aircraft" / "combat_book.toml").read_text()
    bare = text[: text.index("[actuators")]
    assert "[actuators" not in bare and "[mass]" in bare
    path = tmp_path / "bare.toml"
    path.write_text(bare)
    modes = subprocess.run(
        [sys.executable, "-m", "bench.cli", "modes", str(path), "--json"],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert modes.returncode == 0, modes.stderr
    assert json.loads(modes.stdout)["modes"]
    scenario = tmp_path / "run_bare.toml"
    scenario.write_text(
        (configs_dir() / "scenarios" / "triplex_pitch_sas.toml")
        .read_text()
        .replace('aircraft = "combat_book"', f'aircraft = "{path}"')
    )
    ran = subprocess.run(
        [
            sys.executable,
            "-m",
            "bench.cli",
            "run",
            str(scenario),
            "--lockstep",
            "--out",
            str(tmp_path / "r"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert ran.returncode == 2, ran.stderr
    assert f"{path}: actuators: missing required table: a run moves the surfaces" in ran.stderr
    assert not (tmp_path / "r").exists()
