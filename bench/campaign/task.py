"""One campaign run in a worker: the Dask task's function and the row it returns.

The task gets texts, not paths (:class:`~bench.campaign.plan.RunJob`): it writes the aircraft
file to a temporary folder, resolves the scenario from the base text and the run's values,
flies it in lockstep through :func:`bench.runner.run.run_scenario` (the same run as
``hilbench run --lockstep``) and returns one row. A run that raises returns a row with
verdict ``error`` and the traceback instead of failing the task. The run folder goes back
to the client (as file contents) when the run is to be kept: not as expected, an error, or
``--keep-runs``.
"""

from __future__ import annotations

import math
import os
import socket
import tempfile
import time
import traceback
from pathlib import Path
from typing import Any

import msgspec

from bench.campaign.model import Expectation
from bench.campaign.plan import RunJob
from bench.campaign.replays import ReplayCache

FAILURE_EVENTS = ("lane_failed", "passive_failure", "reversion_manual", "sas_disengaged")
"""The events a healthy run must not have (a false alarm)."""
ERROR = "error"
WARM_IMPORTS = "hilbench-warm-imports"
"""The name of the worker plugin (``worker_setup.WarmImports``) that holds the replays."""
KEPT_FILES = ("summary.json", "signals.csv", "events.jsonl")


class RunResult(msgspec.Struct):
    """A finished run: its row and, when it is kept, its folder's files by name."""

    row: dict[str, Any]
    files: dict[str, bytes] = msgspec.field(default_factory=dict)


def run_job(job: RunJob, replays: ReplayCache | None = None) -> RunResult:
    """Fly ``job`` and return its row (never raises for a run that fails or raises).

    ``replays`` keeps the no-fault replays for the next runs: by default, in a Dask worker,
    the worker's own; ``None`` outside one (each run flies its replay).
    """
    start = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="hilbench-campaign-") as tmp:
        folder = Path(tmp) / "run"
        try:
            cache = replays if replays is not None else _worker_replays()
            summary, scenario = _fly(job, Path(tmp), folder, cache)
        except Exception:  # a run that raises is a row, not a failed campaign
            result = error_result(job, traceback.format_exc(limit=8), folder)
        else:
            row = _base_row(job)
            row.update(summary_row(summary, scenario, folder))
            row["expected"], row["unexpected_because"] = judge_expectation(job.expectation, row)
            keep = job.keep_folder or not row["expected"]
            result = RunResult(row, _files(folder, job) if keep else {})
    result.row["wall_time_s"] = time.monotonic() - start
    return result


def error_result(job: RunJob, error: str, folder: Path | None = None) -> RunResult:
    """The ``error`` row of a run that raised (``error`` is its traceback or what Dask said),
    kept with what its folder holds."""
    row = _base_row(job)
    row.update(verdict=ERROR, expected=False, unexpected_because="error", error=error)
    files = _files(folder, job)
    files["error.txt"] = error.encode()
    return RunResult(row, files)


def _fly(
    job: RunJob, tmp: Path, folder: Path, cache: ReplayCache | None
) -> tuple[dict[str, Any], Any]:
    """Run the job's scenario in lockstep into ``folder``, its transients measured against
    its no-fault replay; its summary and scenario."""
    from bench.run_description import describe
    from bench.runner.reference_replay import replay_without_faults
    from bench.runner.run import RunOptions, run_scenario
    from bench.scenario.loader import scenario_from_data

    aircraft = tmp / "aircraft.toml"
    aircraft.write_text(job.aircraft_text, encoding="utf-8")
    data = job.scenario_data()
    data["aircraft"] = str(aircraft)
    scenario = scenario_from_data(Path(f"{job.scenario_name}[run {job.index}]"), data)
    reference = None  # without a cache, run_scenario flies the replay itself (fault_replay)
    if scenario.faults and cache is not None:
        description = describe(scenario)

        def fly() -> Any:
            return replay_without_faults(description, scenario.duration_s)

        reference = cache.get(_replay_key(job), fly)
    options = RunOptions(
        out=folder,
        zenoh=False,
        mavlink=False,
        mcap=False,
        fault_replay=True,
        report=False,
        warm_up=False,
        progress=False,
        transient_reference=reference,
    )
    outcome = run_scenario(scenario, options)
    return outcome.summary, scenario


def _replay_key(job: RunJob) -> str:
    """The key of a run's no-fault replay: its resolved scenario without faults."""
    from bench.campaign.plan import run_key

    data = job.scenario_data()
    data.pop("faults", None)
    return run_key(data, job.aircraft_text)


def _worker_replays() -> ReplayCache | None:
    """This Dask worker's replay cache; ``None`` outside a worker (runs done in-process)."""
    try:
        from distributed import get_worker

        plugin = get_worker().plugins.get(WARM_IMPORTS)
    except (ImportError, ValueError):  # not in a worker
        return None
    return getattr(plugin, "replays", None)


RESULT_COLUMNS = (
    "fault_kind",
    "fault_lane",
    "fault_signal",
    "fault_t_s",
    "fault_magnitude",
    "monitor_threshold",
    "expect",
    "verdict",
    "expected",
    "unexpected_because",
    "detected",
    "detection_time_s",
    "detection_by_lane_s",
    "failure_events",
    "events",
    "transient_reference",
    "worst_transient_surface_deg",
    "worst_transient_q_dps",
    "worst_transient_nz_g",
    "raw_transient_surface_deg",
    "raw_transient_q_dps",
    "raw_transient_nz_g",
    "transients",
    "damping",
    "overruns",
    "criteria",
    "failed_criteria",
    "wall_time_s",
    "worker",
    "error",
)
"""A row's columns after ``index``, ``run_id`` and the axes (see :func:`row_columns`)."""
RUN_DEPENDENT = frozenset({"wall_time_s", "worker"})
"""The columns that differ between two runs of the same job (where and how fast)."""


def row_columns(axis_paths: tuple[str, ...]) -> tuple[str, ...]:
    """Every column of a campaign's rows, in order."""
    return ("index", "run_id", *axis_paths, *RESULT_COLUMNS)


def _base_row(job: RunJob) -> dict[str, Any]:
    """The row's identity: index, key, axis values, the first fault (in the file's units)
    and what was expected; the results empty."""
    row: dict[str, Any] = dict.fromkeys(row_columns(tuple(job.axes)))
    data = job.scenario_data()
    faults = data.get("faults") or [{}]
    first = faults[0]
    row.update(
        index=job.index,
        run_id=job.run_id,
        **job.axes,
        fault_kind=first.get("kind", ""),
        fault_lane=first.get("lane", ""),
        fault_signal=first.get("signal", "*") if first else "",
        fault_t_s=first.get("t_s"),
        fault_magnitude=first.get("magnitude", 0.0) if first else None,
        expect=job.expectation.describe(),
        verdict=ERROR,
        unexpected_because="",
        detection_by_lane_s={},
        events=[],
        transients=[],
        criteria={},
        failed_criteria=[],
        worker=f"{socket.gethostname()}:{os.getpid()}",
        error="",
    )
    return row


def summary_row(summary: dict[str, Any], scenario: Any, folder: Path) -> dict[str, Any]:
    """The row figures of one run's summary (and its ``signals.csv``, for the damping)."""
    from bench.runner.verdict import detection_times

    events = summary["events"]
    times = detection_times(scenario, events)
    detected = bool(times) and all(math.isfinite(t) for t in times)
    transients = summary["transients"]
    criteria = summary["criteria"]
    return {
        "verdict": summary["verdict"],
        "detected": detected if times else None,
        "detection_time_s": max(times) if detected else None,
        "detection_by_lane_s": summary["detection_time_s"],
        "failure_events": sum(1 for event in events if event["kind"] in FAILURE_EVENTS),
        "events": [f"{event['kind']} {event['lane']}".strip() for event in events],
        "transient_reference": transients[0]["reference"] if transients else None,
        "worst_transient_surface_deg": _worst(transients, "surface_deg"),
        "worst_transient_q_dps": _worst(transients, "q_dps"),
        "worst_transient_nz_g": _worst(transients, "nz_g"),
        "raw_transient_surface_deg": _worst(transients, "surface_deg", raw=True),
        "raw_transient_q_dps": _worst(transients, "q_dps", raw=True),
        "raw_transient_nz_g": _worst(transients, "nz_g", raw=True),
        "transients": transients,
        "damping": _damping(scenario, folder),
        "overruns": summary["timing"]["overruns"],
        "criteria": {criterion["name"]: criterion["value"] for criterion in criteria},
        "failed_criteria": [c["name"] for c in criteria if not c["passed"]],
        "monitor_threshold": _monitor_threshold_dps(scenario),
    }


def _monitor_threshold_dps(scenario: Any) -> float | None:
    """The cross-lane monitor's threshold (deg/s) on the first fault's signal, if a rate."""
    from bench.fcc.config import load_fcc_config

    if not scenario.faults:
        return None
    config = load_fcc_config(scenario.fcc, scenario.path, scenario.architecture)
    threshold = config.redundancy.monitor.thresholds_rad_s.get(scenario.faults[0].signal)
    return None if threshold is None else math.degrees(threshold)


def _worst(transients: list[dict[str, Any]], figure: str, *, raw: bool = False) -> float | None:
    """The largest transient figure as judged (against the reference when there was one),
    or ``raw``: the change from the pre-event state."""
    from bench.runner.verdict import transient_figure

    if raw:
        return max((abs(record[f"peak_delta_{figure}"]) for record in transients), default=None)
    return max((transient_figure(record, figure) for record in transients), default=None)


def _damping(scenario: Any, folder: Path) -> float | None:
    """The damping ratio fitted to the free response (``None`` when there is none)."""
    import numpy as np

    from bench.recording import read_signals
    from bench.runner.verdict import measured_damping

    table = read_signals(folder / "signals.csv")
    column = {"q": "q_dps", "p": "p_dps", "r": "r_dps"}[scenario.criteria.damping_signal]
    estimate = measured_damping(
        scenario, np.asarray(table.column("t_s")), np.asarray(table.column(column))
    )
    return None if estimate is None or not math.isfinite(estimate.zeta) else estimate.zeta


def judge_expectation(expectation: Expectation, row: dict[str, Any]) -> tuple[bool, str]:
    """Whether the run showed what was expected, and if not, why."""
    reasons: list[str] = []
    if expectation.verdict is not None and row["verdict"] != expectation.verdict:
        reasons.append(f"verdict {row['verdict']}, expected {expectation.verdict}")
    if expectation.detected is True and not row["detected"]:
        reasons.append("not detected")
    if expectation.detected is False and row["detected"]:
        reasons.append(f"detected after {row['detection_time_s']:.3f} s")
    within = expectation.detected_within_s
    if within is not None and row["detected"] and row["detection_time_s"] > within:
        reasons.append(f"detected after {row['detection_time_s']:.3f} s > {within:g} s")
    if expectation.no_events is True and row["failure_events"]:
        reasons.append(f"{row['failure_events']} failure event(s)")
    if expectation.no_events is False and not row["failure_events"]:
        reasons.append("no failure event")
    return not reasons, "; ".join(reasons)


def _files(folder: Path | None, job: RunJob) -> dict[str, bytes]:
    """The kept run folder's files, with the run's scenario as TOML beside them."""
    import tomli_w

    files = {}
    if folder is not None:
        files = {
            name: (folder / name).read_bytes() for name in KEPT_FILES if (folder / name).is_file()
        }
    files["scenario.toml"] = tomli_w.dumps(job.scenario_data()).encode()
    files["aircraft.toml"] = job.aircraft_text.encode()
    return files
