"""External FCC mode: an FCC that is not hilbench's answers on the CAN buses (plain python-can);
the bench measures its latency, applies its commands and judges them. An autopilot on the
MAVLink HIL endpoint is ``test_px4_hil.py``'s (a peer that behaves like PX4)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
from lane_runs import options, untimed_failures

from bench.recording import read_signals
from bench.runner.run import run_scenario
from bench.scenario.loader import load_scenario

HERE = Path(__file__).parent
GAIN = 0.12
BIAS_DEG = 0.5

EXTERNAL = """
name = "{name}"
aircraft = "combat_book"
mode = "realtime"
duration_s = 2.0
seed = 5

[redundancy]
architecture = "simplex"
lanes = "external"

[links.can]
interface = "zenoh"

[fcc.laws.pitch]
gain = 0.12
authority_deg = 2.0

[[inputs]]
axis = "pitch"
kind = "doublet"
start_s = 1.0
duration_s = 0.5
amplitude_deg = 1.0

[criteria]
forbid_events = ["lane_failed", "reversion_manual"]
"""


def _scenario(tmp_path: Path, name: str) -> Path:
    path = tmp_path / f"{name}.toml"
    path.write_text(EXTERNAL.format(name=name))
    return path


def _applied(folder: Path) -> None:
    """The bench flew the external law: eta_cmd = BIAS - GAIN * q (within a sample's lag)."""
    signals = read_signals(folder / "signals.csv")
    t = signals.column("t_s")
    late = t > 0.5
    expected = BIAS_DEG - GAIN * signals.column("q_dps_A")[late]
    applied = signals.column("eta_cmd_deg")[late]
    assert np.nanmedian(np.abs(applied - expected)) < 0.05
    assert np.nanmedian(applied) > 0.3  # the bias arrived: commands were applied, not pilot only


def test_a_plain_python_can_fcc_answers_on_the_zenoh_buses(tmp_path: Path, endpoint: str) -> None:
    fcc = subprocess.Popen(
        [
            sys.executable,
            str(HERE / "external_fcc.py"),
            "zenoh",
            "hilbench-laneA",
            "11",
            "200",
            str(GAIN),
            str(BIAS_DEG),
            "30",
            f"endpoint={endpoint}",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert fcc.stdout is not None
        assert fcc.stdout.readline().strip() == "READY", fcc.stderr
        outcome = run_scenario(
            load_scenario(_scenario(tmp_path, "external_can")), options(tmp_path, endpoint)
        )
    finally:
        fcc.terminate()
        fcc.wait(10)
    summary = outcome.summary
    failed = untimed_failures(summary)
    assert not failed, failed
    latency = summary["latency_us"]["can_A"]
    assert latency["n"] > 250  # 200 Hz for 2 s, each command traced to its sample
    assert 0.0 < latency["p50"] < 20_000.0
    # every command frame valid ("stale" is no frame's fault but a late answer on a busy host;
    # a silence long enough to matter fails the lane, which forbid_events refuses)
    rejects = summary["can"]["rejects"]["A"]
    assert sum(count for reason, count in rejects.items() if reason != "stale") == 0, rejects
    assert summary["lanes"]["hosting"] == "external"
    _applied(outcome.folder)
