"""``hilbench --help`` lists every command without loading the heavy libraries."""

from __future__ import annotations

import pkgutil
import subprocess
import sys

import pytest

from bench import commands
from bench.cli import command_names, main
from bench.paths import configs_dir

HEAVY = ("control", "scipy", "matplotlib", "cantools")


def test_top_level_help_lists_every_command_and_loads_no_heavy_library() -> None:
    probe = (
        "import sys\n"
        "from bench.cli import main\n"
        "try:\n"
        "    main(['--help'])\n"
        "except SystemExit:\n"
        "    pass\n"
        f"print('LOADED', sorted(m for m in {HEAVY!r} if m in sys.modules))\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, timeout=60, check=True
    )
    for name in command_names():
        assert name in result.stdout
    assert "LOADED []" in result.stdout


def test_the_commands_are_the_modules_of_bench_commands() -> None:
    modules = sorted(info.name for info in pkgutil.iter_modules(commands.__path__))
    assert command_names() == modules
    assert {"run", "bench", "campaign", "report"} <= set(modules)


@pytest.mark.parametrize(("command", "folder"), [("modes", "aircraft"), ("run", "scenarios")])
def test_help_names_every_shipped_config(
    command: str, folder: str, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit):
        main([command, "--help"])
    shown = " ".join(capsys.readouterr().out.split())
    names = sorted(path.stem for path in (configs_dir() / folder).glob("*.toml"))
    assert names and ", ".join(names) in shown


def test_run_help_gives_the_warm_up_the_run_flies(capsys: pytest.CaptureFixture[str]) -> None:
    from bench.runner.run import WARM_UP_S

    with pytest.raises(SystemExit):
        main(["run", "--help"])
    shown = " ".join(capsys.readouterr().out.split())
    assert f"by default {WARM_UP_S:g} s of it runs first in lockstep" in shown
