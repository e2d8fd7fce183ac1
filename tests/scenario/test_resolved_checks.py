"""Settings that only make sense with the rest of the scenario, or with what is installed, are
refused when the scenario is resolved (before any process or bus opens), naming file and key;
the command line's endpoints are checked the same way, naming the option."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from bench.errors import ScenarioError
from bench.paths import configs_dir
from bench.run_description import describe
from bench.scenario.loader import load_scenario

BAD_LINKS = [
    ('[links.can]\ninterface = "nonsense"\n', "links.can.interface", "no python-can interface"),
    ('[links.can]\nchannels = { X = "foo" }\n', "links.can.channels.X", "no lane 'X' in triplex"),
    ("[links.can]\nlane_options = { D = { port = 1 } }\n", "links.can.lane_options.D", "no lane"),
    ('[links.mavlink]\ntelemetry_url = "bogus:xx"\n', "links.mavlink.telemetry_url", "bogus:xx"),
    ('[links.mavlink]\ntelemetry_url = "udpout:host"\n', "links.mavlink.telemetry_url", "PORT"),
    ('[links.zenoh]\nlisten = ["garbage"]\n', "links.zenoh.listen.0", "not a zenoh endpoint"),
    ('[links.zenoh]\nconnect = ["tcp/"]\n', "links.zenoh.connect.0", "not a zenoh endpoint"),
]


def _with(tmp_path: Path, extra: str) -> Path:
    path = tmp_path / "bad.toml"
    text = (configs_dir() / "scenarios" / "triplex_pitch_sas.toml").read_text()
    path.write_text(f"{text}\n{extra}")
    return path


@pytest.mark.parametrize(("extra", "key", "says"), BAD_LINKS, ids=[k for _, k, _ in BAD_LINKS])
def test_a_bad_link_setting_is_refused_naming_file_and_key(
    tmp_path: Path, extra: str, key: str, says: str
) -> None:
    path = _with(tmp_path, extra)
    with pytest.raises(ScenarioError) as refused:
        describe(load_scenario(path))
    assert refused.value.key == key and refused.value.path == path
    assert says in str(refused.value)


def test_the_shipped_scenarios_pass_the_checks() -> None:
    for path in sorted((configs_dir() / "scenarios").glob("*.toml")):
        describe(load_scenario(path))


@pytest.mark.parametrize(
    ("option", "value"), [("--mavlink-url", "udpout:nohost"), ("--zenoh-endpoint", "127.0.0.1")]
)
def test_a_bad_endpoint_on_the_command_line_exits_2_naming_the_option(
    tmp_path: Path, option: str, value: str
) -> None:
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "bench.cli",
            "run",
            "--lockstep",
            "--out",
            str(tmp_path / "r"),
            option,
            value,
        ],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert done.returncode == 2, done.stderr
    assert f"hilbench run: error: {option}:" in done.stderr and value in done.stderr
    assert not (tmp_path / "r").exists()  # refused before the run folder was made


def test_a_collective_on_an_aircraft_without_one_is_refused_naming_the_key(
    tmp_path: Path,
) -> None:
    step = '[[inputs]]\naxis = "collective"\nkind = "step"\nstart_s = 1.0\namplitude_deg = 1.0\n'
    path = _with(tmp_path, step)
    scenario = load_scenario(path)
    index = [i.axis.value for i in scenario.inputs].index("collective")
    with pytest.raises(ScenarioError, match="no collective actuator") as refused:
        describe(scenario)
    assert refused.value.key == f"inputs.{index}.axis"
    law = _with(tmp_path, "[fcc.laws.helicopter.collective]\nnz_gain = 10.0\n")
    with pytest.raises(ScenarioError) as refused:
        describe(load_scenario(law))
    assert refused.value.key == "fcc.laws.helicopter.collective"


def test_only_an_aircraft_with_a_collective_puts_it_on_the_bus() -> None:
    fixed_wing = describe(load_scenario("triplex_pitch_sas")).id_map
    helicopter = describe(load_scenario("heli_hover_collective")).id_map
    collective_ids = {203, 213, 223, 404}
    assert not collective_ids & {s.can_id for s in fixed_wing.signals}
    assert collective_ids <= {s.can_id for s in helicopter.signals}
