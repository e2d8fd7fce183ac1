"""Every shipped scenario runs in lockstep through the real links and gets its verdict."""

from __future__ import annotations

import json
import math
from pathlib import Path

import msgspec
import pytest

from bench.paths import configs_dir
from bench.recording import read_events, read_signals
from bench.runner.run import RunOptions, run_scenario
from bench.scenario.loader import load_scenario
from bench.scenario.model import RunMode

SCENARIOS = sorted(path.stem for path in (configs_dir() / "scenarios").glob("*.toml"))
REQUIRED = (
    "triplex_pitch_sas",
    "triplex_gyro_hardover",
    "triplex_second_failure",
    "duplex_lane_failure",
    "dual_dual_failures",
    "yaw_damper_dutch_roll",
)


def test_the_required_scenarios_are_shipped() -> None:
    assert set(REQUIRED) <= set(SCENARIOS)


@pytest.mark.parametrize("name", SCENARIOS)
def test_scenario_passes_in_lockstep(name: str, quick_options: RunOptions) -> None:
    scenario = load_scenario(name)
    outcome = run_scenario(scenario, msgspec.structs.replace(quick_options, mode=RunMode.LOCKSTEP))
    summary = outcome.summary
    failed = [c for c in summary["criteria"] if not c["passed"]]
    assert summary["verdict"] == "pass", failed
    assert outcome.exit_code == 0
    assert summary["mode"] == "lockstep"
    assert summary["sim_time_s"] == pytest.approx(scenario.duration_s, abs=1e-9)
    assert summary["criteria"], "a shipped scenario must judge something"
    # the run went through the CAN links: AHRS frames out, commands back, nothing rejected
    assert summary["can"]["frames_sent"] > 0 and summary["can"]["frames_received"] > 0
    for lane, counters in summary["can"]["rejects"].items():
        # a killed lane's last command going stale is its detection, not a bad frame
        assert sum(v for k, v in counters.items() if k != "stale") == 0, (lane, counters)
    on_disk = json.loads((outcome.folder / "summary.json").read_text())
    assert on_disk["verdict"] == "pass"
    events = read_events(outcome.folder / "events.jsonl")
    assert [e["kind"] for e in events.events] == [e["kind"] for e in summary["events"]]
    assert (outcome.folder / "mavlink.tlog").stat().st_size > 0
    for lane in summary["latency_us"]:
        assert summary["latency_us"][lane]["n"] > 0


def test_failure_scenario_fails_when_its_criterion_is_tightened(
    tmp_path: Path, quick_options: RunOptions
) -> None:
    """The verdict is computed, not assumed: an impossible detection limit fails the run."""
    source = (configs_dir() / "scenarios" / "triplex_gyro_hardover.toml").read_text()
    path = tmp_path / "tight.toml"
    path.write_text(source.replace("max_detection_time_s = 0.05", "max_detection_time_s = 0.001"))
    outcome = run_scenario(load_scenario(path), quick_options)
    assert outcome.summary["verdict"] == "fail"
    assert outcome.exit_code == 1
    detection = next(c for c in outcome.summary["criteria"] if c["name"] == "max_detection_time_s")
    # 5 consecutive miscompares at the 200 Hz FCC rate: declared 4 frames after the first
    assert detection["value"] == pytest.approx(0.02, abs=0.0055)
    assert not detection["passed"]


def test_two_lockstep_runs_with_the_same_seed_are_identical(tmp_path: Path) -> None:
    scenario = load_scenario("triplex_gyro_hardover")
    texts = []
    for index in range(2):
        options = RunOptions(
            mode=RunMode.LOCKSTEP,
            duration_s=6.0,
            out=tmp_path / f"run{index}",
            zenoh=False,
            mavlink=False,
            report=False,
        )
        outcome = run_scenario(scenario, options)
        texts.append((outcome.folder / "signals.csv").read_bytes())
    assert texts[0] == texts[1]
    other = run_scenario(
        scenario,
        RunOptions(
            mode=RunMode.LOCKSTEP,
            duration_s=6.0,
            seed=99,
            out=tmp_path / "other",
            zenoh=False,
            mavlink=False,
            report=False,
        ),
    )
    assert (other.folder / "signals.csv").read_bytes() != texts[0]


def test_signals_hold_the_required_columns_and_lane_votes(quick_options: RunOptions) -> None:
    scenario = load_scenario("triplex_gyro_hardover")
    outcome = run_scenario(scenario, msgspec.structs.replace(quick_options, duration_s=6.0))
    table = read_signals(outcome.folder / "signals.csv")
    for column in (
        "t_s",
        "q_dps",
        "theta_deg",
        "alpha_deg",
        "nz_g",
        "p_dps",
        "r_dps",
        "phi_deg",
        "beta_deg",
        "eta_deg",
        "xi_deg",
        "zeta_deg",
        "eta_cmd_deg",
        "q_dps_A",
        "q_dps_B",
        "q_dps_C",
        "q_dps_voted",
    ):
        assert column in table.columns
    t = table.column("t_s")
    failed_b = table.column("q_dps_B")
    voted = table.column("q_dps_voted")
    truth = table.column("q_dps")
    after = [i for i, time in enumerate(t) if time > 5.05]
    # lane B reads its 20 deg/s hardover, the vote stays with the aircraft
    assert all(failed_b[i] == pytest.approx(20.0, abs=1e-3) for i in after)
    assert max(abs(voted[i] - truth[i]) for i in after) < 0.5
    assert all(not math.isnan(v) for v in voted)


def test_garbage_frames_on_a_lane_bus_are_rejected_and_counted_by_every_lane_that_reads_it(
    tmp_path: Path,
) -> None:
    """A ``garbage_frames`` fault puts random frames on lane B's bus (in-process interface,
    batch reads): every FCC lane's receiver of that bus rejects and counts them, none of the
    other buses sees one, and the run flies on."""
    text = (configs_dir() / "scenarios" / "triplex_pitch_sas.toml").read_text()
    text = text.replace("compare_without_sas = true", "compare_without_sas = false")
    text += '\n[[faults]]\nt_s = 0.5\nlane = "B"\nkind = "garbage_frames"\nduration_s = 0.5\n'
    path = tmp_path / "garbage.toml"
    path.write_text(text)
    outcome = run_scenario(
        load_scenario(path),
        RunOptions(
            mode=RunMode.LOCKSTEP, duration_s=1.5, out=tmp_path / "run", report=False, zenoh=False
        ),
    )
    rejects = outcome.summary["lanes"]["rejects"]
    assert set(rejects) == {"A", "B", "C"}
    garbage = [sum(rejects[lane]["B"].values()) for lane in "ABC"]
    assert garbage[0] > 50 and garbage[0] == garbage[1] == garbage[2]  # 100 garbage frames
    assert rejects["A"]["B"]["unknown_id"] > 0 or rejects["A"]["B"]["wrong_dlc"] > 0
    for lane in "ABC":
        for bus in ("A", "C"):
            assert sum(rejects[lane][bus].values()) == 0
    assert "lane_failed" not in [event["kind"] for event in outcome.summary["events"]]
