"""``hilbench --help`` lists every command without loading the heavy libraries."""

from __future__ import annotations

import subprocess
import sys

from bench.cli import command_names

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
