"""Real-time headroom: execution times and load in the summary, the capacity check before the
clock starts (refusal, ``--force``), the default timing criterion of real-time runs, and the
stop of a run that falls behind beyond recovery (a host simulated 50 times slower)."""

from __future__ import annotations

import io
import json
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from types import SimpleNamespace

import pytest

from bench.clock import ScaledClock
from bench.fcc.lane_state import LaneHealth
from bench.paths import configs_dir
from bench.report import build_report
from bench.runner import run as run_module
from bench.runner.capacity import WARM_UP_SKIP_S, CapacityError
from bench.runner.progress import ProgressLine
from bench.runner.run import RunOptions, run_scenario
from bench.runner.verdict import DEFAULT_MAX_LATENESS_PERIODS, DEFAULT_MAX_OVERRUN_FRACTION
from bench.scenario.loader import load_scenario
from bench.scenario.model import OverloadAction, RunMode
from links.errors import LinkConfigurationError
from links.zenoh.monitor import MonitorSubscriber

HILBENCH = [sys.executable, "-m", "bench.cli"]


def _scenario(tmp_path: Path, name: str, rates: str, extra: str = "") -> Path:
    """The default scenario, real time, no SAS comparison, other rates, no criteria."""
    text = (configs_dir() / "scenarios" / "triplex_pitch_sas.toml").read_text()
    text = text.replace('name = "triplex_pitch_sas"', f'name = "{name}"')
    text = text.replace("compare_without_sas = true", "compare_without_sas = false")
    head, _, _ = text.partition("[rates]")
    body = text.partition("[redundancy]")[2].partition("[criteria]")[0]
    path = tmp_path / f"{name}.toml"
    path.write_text(f"{head}[rates]\n{rates}\n[redundancy]{body}{extra}")
    return path


HEAVY_RATES = "plant_hz = 20000\nahrs_hz = 1000\nfcc_hz = 1000\nrecord_hz = 100\n"
"""A 50 us cycle: every 20th cycle samples and sends the AHRS (about 100 us of work here, and
more on a slower host), so the p99 cycle cannot fit 70 % of the period on any host."""


def _run_cli(args: list[str], timeout_s: float = 120.0) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [*HILBENCH, "run", *args], capture_output=True, text=True, timeout=timeout_s
    )


def _common(tmp_path: Path, free_port: Callable[..., int]) -> list[str]:
    return [
        "--no-report",
        "--no-zenoh",
        "--mavlink-url",
        f"udpout:127.0.0.1:{free_port(socket.SOCK_DGRAM)}",
        "--out",
        str(tmp_path / "run"),
        "--overwrite",
    ]


def test_a_scenario_whose_cycle_cannot_fit_is_refused_with_the_figures_and_force_runs_it(
    tmp_path: Path, free_port: Callable[..., int]
) -> None:
    path = _scenario(tmp_path, "heavy", HEAVY_RATES)
    refused = _run_cli([str(path), "--duration", "0.5", *_common(tmp_path, free_port)])
    assert refused.returncode == 2, refused.stderr
    message = refused.stderr
    assert "hilbench run: error: heavy: this host cannot hold the scenario in real time" in message
    for part in ("us of CPU at p99", "of its 50 us period", "max_load 70%", "--lockstep"):
        assert part in message, message
    assert "plant_hz" in message and "--force" in message and "not started" in message
    assert 'lanes = "process"' in message  # inline lanes: moving them is a way out
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["verdict"] == "refused" and summary["sim_time_s"] == 0.0
    capacity = summary["capacity"]
    assert capacity["source"] == "lockstep warm-up" and not capacity["fits"]
    assert capacity["load_p99"] > 0.7
    assert capacity["execution_cpu_us"]["p99"] == pytest.approx(capacity["load_p99"] * 50.0)

    forced = _run_cli(
        [str(path), "--duration", "0.5", "--force", "--json", *_common(tmp_path, free_port)]
    )
    assert forced.returncode in (0, 1), forced.stderr
    summary = json.loads(forced.stdout)
    assert summary["capacity"]["forced"] and not summary["capacity"]["fits"]
    assert summary["verdict"] in ("pass", "fail")
    names = {criterion["name"] for criterion in summary["criteria"]}
    assert {"max_overrun_fraction", "max_lateness_periods"} <= names  # judged as usual


def test_a_scenario_that_fits_runs_and_reports_its_execution_time_and_load(
    tmp_path: Path, free_port: Callable[..., int]
) -> None:
    path = _scenario(tmp_path, "light", "plant_hz = 200\nahrs_hz = 100\nfcc_hz = 100\n")
    # a generous max_load: a 5 ms cycle of this light scenario fits on any host this runs on
    done = _run_cli(
        [str(path), "--duration", "1", "--max-load", "0.9", "--json", *_common(tmp_path, free_port)]
    )
    assert done.returncode in (0, 1), done.stderr
    summary = json.loads(done.stdout)
    capacity = summary["capacity"]
    assert capacity["fits"] and not capacity["forced"] and capacity["max_load"] == 0.9
    # the warm-up's cycles at 200 Hz but those of its cold start
    assert capacity["cycles"] == round((run_module.WARM_UP_S - WARM_UP_SKIP_S) * 200)
    timing = summary["timing"]
    assert timing["period_us"] == pytest.approx(5000.0)
    execution, load = timing["execution_us"], timing["load"]
    assert 0.0 < execution["p50"] <= execution["p99"] <= execution["max"]
    assert load["p50"] == pytest.approx(execution["p50"] / 5000.0)
    assert load["p99"] == pytest.approx(execution["p99"] / 5000.0)
    cpu = timing["execution_cpu_us"]
    assert 0.0 < cpu["p50"] <= cpu["p99"] <= cpu["max"]
    # a cycle that ended past the next deadline took more than the period from its wake-up,
    # so without overruns no cycle's work took more than a period
    if timing["overruns"] == 0:
        assert execution["max"] <= timing["period_us"] + timing["lateness_us"]["max"]
    criteria = {c["name"]: c for c in summary["criteria"]}
    assert criteria["max_overrun_fraction"]["limit"] == DEFAULT_MAX_OVERRUN_FRACTION
    assert criteria["max_lateness_periods"]["limit"] == DEFAULT_MAX_LATENESS_PERIODS
    assert criteria["max_overrun_fraction"]["value"] == pytest.approx(
        timing["overruns"] / timing["cycles"]
    )
    assert criteria["max_lateness_periods"]["value"] == pytest.approx(
        timing["lateness_us"]["max"] / 5000.0
    )


def test_lockstep_runs_get_no_default_timing_criterion_and_no_capacity_check(
    tmp_path: Path,
) -> None:
    path = _scenario(tmp_path, "stepped", "plant_hz = 200\nahrs_hz = 100\nfcc_hz = 100\n")
    outcome = run_scenario(
        load_scenario(path),
        RunOptions(
            mode=RunMode.LOCKSTEP, duration_s=0.5, out=tmp_path / "ls", report=False, zenoh=False
        ),
    )
    names = {criterion["name"] for criterion in outcome.summary["criteria"]}
    assert not names & {"max_overrun_fraction", "max_lateness_periods", "kept_real_time"}
    assert "capacity" not in outcome.summary
    assert outcome.summary["timing"]["execution_us"]["p50"] > 0.0  # measured in lockstep too
    assert "execution_cpu_us" not in outcome.summary["timing"]  # not on the CPU clock


def _slow_host(monkeypatch: pytest.MonkeyPatch) -> None:
    """The run's wall clock runs 50 times fast: a host 50 times slower than this one."""
    monkeypatch.setattr(run_module, "WallClock", lambda **spin: ScaledClock(50.0, **spin))


def _light_options(
    tmp_path: Path,
    free_port: Callable[..., int],
    *,
    duration_s: float = 3.0,
    on_overload: OverloadAction | None = None,
    max_load: float | None = None,
) -> RunOptions:
    return RunOptions(
        duration_s=duration_s,
        out=tmp_path / "slow",
        report=False,
        zenoh=False,
        mavlink_url=f"udpout:127.0.0.1:{free_port(socket.SOCK_DGRAM)}",
        on_overload=on_overload,
        max_load=max_load,
    )


def test_a_run_that_falls_behind_beyond_recovery_stops_and_fails(
    tmp_path: Path, free_port: Callable[..., int], monkeypatch: pytest.MonkeyPatch
) -> None:
    _slow_host(monkeypatch)
    scenario = load_scenario(_scenario(tmp_path, "slow", "plant_hz = 1000\n"))
    outcome = run_scenario(scenario, _light_options(tmp_path, free_port))
    summary = outcome.summary
    assert summary["verdict"] == "fail" and outcome.exit_code == 1
    assert summary["sim_time_s"] < 3.0  # stopped early
    kept = next(c for c in summary["criteria"] if c["name"] == "kept_real_time")
    assert not kept["passed"] and kept["value"] > scenario.timing.max_behind_s
    assert "max_behind_s" in kept["note"] and "--lockstep" in kept["note"]


def test_on_overload_continue_flies_to_the_end_and_the_default_criteria_fail_it(
    tmp_path: Path, free_port: Callable[..., int], monkeypatch: pytest.MonkeyPatch
) -> None:
    _slow_host(monkeypatch)
    scenario = load_scenario(
        _scenario(tmp_path, "slow", "plant_hz = 100\nahrs_hz = 50\nfcc_hz = 50\nrecord_hz = 50\n")
    )
    outcome = run_scenario(
        scenario, _light_options(tmp_path, free_port, on_overload=OverloadAction.CONTINUE)
    )
    summary = outcome.summary
    assert summary["sim_time_s"] == pytest.approx(3.0)
    assert summary["verdict"] == "fail"
    failed = {c["name"] for c in summary["criteria"] if not c["passed"]}
    assert "max_overrun_fraction" in failed and "kept_real_time" not in failed


def test_the_capacity_check_of_lanes_elsewhere_is_made_on_the_runs_first_second(
    tmp_path: Path, free_port: Callable[..., int]
) -> None:
    """An external FCC that nobody runs: the bench's own cycle is measured in the run's first
    second; a max_load no cycle can meet stops the run there, exit 2, figures kept."""
    path = _scenario(
        tmp_path,
        "external",
        "plant_hz = 200\nahrs_hz = 100\nfcc_hz = 100\n",
    )
    path.write_text(path.read_text().replace('lanes = "inline"', 'lanes = "external"'))
    with pytest.raises(CapacityError, match="first 1 s of the run") as refused:
        run_scenario(
            load_scenario(path), _light_options(tmp_path, free_port, max_load=1e-6, duration_s=5.0)
        )
    assert "stopped after 200 cycles" in str(refused.value)
    assert 'lanes = "process"' not in str(refused.value)  # the lanes are not the bench's
    summary = json.loads((tmp_path / "slow" / "summary.json").read_text())
    assert summary["verdict"] == "refused"
    assert summary["capacity"]["source"] == "first 1 s of the run"
    assert summary["capacity"]["cycles"] == 200


def test_execution_time_and_load_are_live_on_zenoh_on_the_progress_line_and_in_the_report(
    tmp_path: Path, free_port: Callable[..., int]
) -> None:
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    path = _scenario(tmp_path, "watched", "plant_hz = 200\nahrs_hz = 100\nfcc_hz = 100\n")
    bench = subprocess.Popen(
        [
            *HILBENCH,
            "run",
            str(path),
            "--duration",
            "30",
            "--force",
            "--out",
            str(tmp_path / "run"),
            "--zenoh-endpoint",
            endpoint,
            "--mavlink-url",
            f"udpout:127.0.0.1:{free_port(socket.SOCK_DGRAM)}",
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        deadline = time.monotonic() + 60.0
        subscriber = None
        while subscriber is None:
            try:
                subscriber = MonitorSubscriber(endpoint, run="watched")
            except LinkConfigurationError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.2)
        with subscriber:
            timing = subscriber.wait_for(
                lambda m: m.topic == "timing" and m.payload["cycles"] > 0, 60.0
            )
        assert timing is not None
        payload = timing.payload
        execution, load = payload["execution_us"], payload["load"]
        assert 0.0 < execution["p50"] <= execution["p99"] <= execution["max"]
        assert load["p99"] == pytest.approx(execution["p99"] / payload["period_us"])
        assert payload["period_us"] == pytest.approx(5000.0)
    finally:
        bench.send_signal(signal.SIGINT)
        bench.wait(60)
    build_report(tmp_path / "run")
    plot = tmp_path / "run" / "plot-execution.png"
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "plot-execution.png" in (tmp_path / "run" / "report.html").read_text()


def test_the_progress_line_shows_the_recent_load() -> None:
    stream = io.StringIO()
    line = ProgressLine(10.0, stream)
    rig = SimpleNamespace(  # what the progress line reads of a rig
        lanes=("A", "B"),
        manager=SimpleNamespace(
            lanes=SimpleNamespace(health={"A": LaneHealth.HEALTHY, "B": LaneHealth.FAILED})
        ),
        sas_state=SimpleNamespace(value="engaged"),
    )
    line.update(1.0, rig, lambda: 0.34)  # type: ignore[arg-type]
    line.close()
    shown = stream.getvalue()
    assert "load  34%" in shown and "SAS engaged" in shown and "B:failed" in shown
