"""``[timing]`` and the timing criteria of a scenario: defaults, values, and bad ones named by
file and key (exit 2 from the command line, before anything opens)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from bench.errors import ScenarioError
from bench.scenario.loader import load_scenario
from bench.scenario.model import OverloadAction, TimingSettings


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "timing.toml"
    path.write_text('name = "timing"\n' + text)
    return path


def test_defaults_and_values() -> None:
    assert TimingSettings() == TimingSettings(0.7, OverloadAction.STOP, 0.5)


def test_the_table_and_the_criteria_are_read(tmp_path: Path) -> None:
    scenario = load_scenario(
        _write(
            tmp_path,
            '[timing]\nmax_load = 0.5\non_overload = "continue"\nmax_behind_s = 2\n'
            "pin_loop = false\nloop_cpu = 1\nbusy_wait = true\n"
            "[criteria]\nmax_overrun_fraction = 0.02\nmax_lateness_periods = 4\n",
        )
    )
    assert scenario.timing == TimingSettings(0.5, OverloadAction.CONTINUE, 2.0, False, 1, True)
    assert scenario.criteria.max_overrun_fraction == 0.02
    assert scenario.criteria.max_lateness_periods == 4.0


@pytest.mark.parametrize(
    ("text", "key"),
    [
        ("[timing]\nmax_load = 0\n", "timing.max_load"),
        ("[timing]\nmax_load = 1.5\n", "timing.max_load"),
        ('[timing]\non_overload = "pause"\n', "timing.on_overload"),
        ("[timing]\nmax_behind_s = -1\n", "timing.max_behind_s"),
        ("[timing]\nmax_lode = 0.5\n", "timing"),
        ('[timing]\npin_loop = "yes"\n', "timing.pin_loop"),
        ("[timing]\nbusy_wait = 1\n", "timing.busy_wait"),
        ("[timing]\nloop_cpu = -1\n", "timing.loop_cpu"),
        ("[timing]\nloop_cpu = 0.5\n", "timing.loop_cpu"),
        ("[criteria]\nmax_overrun_fraction = 2\n", "criteria.max_overrun_fraction"),
        ("[criteria]\nmax_lateness_periods = 0\n", "criteria.max_lateness_periods"),
    ],
)
def test_bad_values_name_file_and_key(tmp_path: Path, text: str, key: str) -> None:
    path = _write(tmp_path, text)
    with pytest.raises(ScenarioError) as error:
        load_scenario(path)
    assert str(path) in str(error.value) and key in str(error.value)


def test_the_command_line_exits_2_on_a_bad_timing_table_or_max_load(tmp_path: Path) -> None:
    path = _write(tmp_path, "[timing]\nmax_load = 3\n")
    bad_file = subprocess.run(
        [sys.executable, "-m", "bench.cli", "run", str(path)], capture_output=True, text=True
    )
    assert bad_file.returncode == 2 and "timing.max_load" in bad_file.stderr
    bad_option = subprocess.run(
        [sys.executable, "-m", "bench.cli", "run", "--max-load", "0"],
        capture_output=True,
        text=True,
    )
    assert bad_option.returncode == 2 and "--max-load" in bad_option.stderr
