"""``hilbench run`` on the command line: JSON summary, exit codes, errors naming file and key."""

from __future__ import annotations

import json
import socket
from collections.abc import Callable
from pathlib import Path

import pytest

from bench.cli import main
from bench.paths import configs_dir


def test_json_summary_with_an_undetected_fault(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The run ends before the fault at 5 s: detection is infinite, printed as null, exit 1."""
    code = main(
        [
            "run",
            "triplex_gyro_hardover",
            "--lockstep",
            "--duration",
            "3",
            "--out",
            str(tmp_path / "run"),
            "--no-zenoh",
            "--no-mavlink",
            "--no-report",
            "--json",
        ]
    )
    summary = json.loads(capsys.readouterr().out)
    assert code == 1
    assert summary["verdict"] == "fail"
    detection = next(c for c in summary["criteria"] if c["name"] == "max_detection_time_s")
    assert detection["value"] is None and detection["passed"] is False
    assert json.loads((tmp_path / "run" / "summary.json").read_text())["verdict"] == "fail"


def test_a_run_too_short_for_its_damping_window_says_how_long_to_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The default doublet ends at 3 s; the damping fit needs 3.5-6.5 s of free response."""
    argv = ["run", "--lockstep", "--out", str(tmp_path / "run"), "--no-zenoh", "--no-mavlink"]
    code = main([*argv, "--no-report", "--duration", "3"])
    out = capsys.readouterr().out
    assert code == 1
    line = next(line for line in out.splitlines() if "min_damping" in line)
    assert "[FAIL]" in line and "3.5-6.5 s" in line and "run at least 6.5 s" in line
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    damping = next(c for c in summary["criteria"] if c["name"] == "min_damping")
    assert damping["value"] is None and "run at least 6.5 s" in damping["note"]


def test_the_terminal_shows_criteria_to_four_digits_and_the_summary_keeps_them_all(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["run", "--lockstep", "--out", str(tmp_path / "run"), "--no-zenoh", "--no-mavlink"]
    assert main([*argv, "--no-report", "--duration", "7"]) == 0
    line = next(line for line in capsys.readouterr().out.splitlines() if "min_damping" in line)
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    damping = next(c for c in summary["criteria"] if c["name"] == "min_damping")
    assert isinstance(damping["value"], float)
    assert f"min_damping: {damping['value']:.4g} (limit 0.3)" in line
    assert repr(damping["value"]) not in line  # the full float has more than four digits


def test_bad_scenario_exits_2_naming_file_and_key(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "bad.toml"
    path.write_text("[rates]\nplant_hz = 1000\nahrs_hz = 300\n")
    assert main(["run", str(path), "--out", str(tmp_path / "run")]) == 2
    error = capsys.readouterr().err
    assert str(path) in error and "rates.ahrs_hz" in error


def test_non_empty_out_folder_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "busy"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    assert main(["run", "triplex_gyro_hardover", "--lockstep", "--out", str(out)]) == 2
    assert str(out) in capsys.readouterr().err
    assert (out / "keep.txt").read_text() == "mine"


def test_a_run_folder_has_every_output(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], free_port: Callable[..., int]
) -> None:
    """Summary, signals, events, CAN logs per bus, tlog, and the report with its plots."""
    out = tmp_path / "run"
    code = main(
        [
            "run",
            "duplex_lane_failure",
            "--lockstep",
            "--duration",
            "7",
            "--out",
            str(out),
            "--no-zenoh",
            "--mavlink-url",
            f"udpout:127.0.0.1:{free_port(socket.SOCK_DGRAM)}",
        ]
    )
    assert code == 0, capsys.readouterr().out
    for name in (
        "summary.json",
        "signals.csv",
        "events.jsonl",
        "mavlink.tlog",
        "report.html",
        "can-A.log",
        "can-A.asc",
        "can-B.log",
        "can-B.asc",
    ):
        assert (out / name).stat().st_size > 0, name
    html = (out / "report.html").read_text()
    plots = sorted(out.glob("plot-*.png"))
    assert len(plots) >= 4
    for plot in plots:
        assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert plot.name in html
    assert "passive_failure" in html


@pytest.mark.realtime
def test_a_run_that_overruns_says_how_many_cycles_and_how_to_check_the_machine(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """At 10 kHz the AHRS cycle alone outlasts its 0.1 ms period: overruns are certain (the
    capacity check would refuse the run: --force flies it)."""
    text = (configs_dir() / "scenarios" / "triplex_pitch_sas.toml").read_text()
    for old, new in (
        ("plant_hz = 1000", "plant_hz = 10000"),
        ("max_overruns = 1000", "max_overruns = 0"),
    ):
        assert old in text
        text = text.replace(old, new)
    path = tmp_path / "overrun.toml"
    path.write_text(text)
    argv = ["run", str(path), "--realtime", "--duration", "0.3", "--out", str(tmp_path / "run")]
    code = main([*argv, "--force", "--no-zenoh", "--no-mavlink", "--no-report"])
    out = capsys.readouterr().out
    assert code == 1
    line = next(line for line in out.splitlines() if "max_overruns" in line)
    assert "[FAIL]" in line and "of 3000 cycles" in line
    assert "hilbench bench --only lateness" in line
