"""Another run overlaid on a run's report: the same manoeuvre flown on another aircraft.

``hilbench report RUN_DIR --compare OTHER_RUN`` puts OTHER_RUN's recorded truth into the
report's comparison (summary-shaped, in memory only: ``summary.json`` is not changed), so the
response plots draw it beside the run's own (e.g. ``f16_large_pull`` on the JSBSim F-16
against ``f16_large_pull_linear`` on its linearisation) and the page lists both peaks.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from bench.errors import BenchError
from bench.recording import RecordingError, RunFolder, read_signals, read_summary
from bench.recording.signals import STATE_COLUMNS, SURFACE_POSITION_COLUMNS
from bench.report.loading import RunData

OVERLAID = (*STATE_COLUMNS, *SURFACE_POSITION_COLUMNS)
"""The truth and surface columns drawn from the other run, where both runs have them."""
PEAKS = ("q_dps", "alpha_deg", "nz_g")


def overlay_run(data: RunData, other_dir: Path) -> None:
    """Set ``data``'s comparison to the run in ``other_dir`` (its series and both runs'
    peaks); ``BenchError`` naming the folder when it holds no readable ``signals.csv``."""
    other = RunFolder.open(other_dir)
    try:
        signals = read_signals(other.signals_path)
    except (RecordingError, OSError) as error:
        raise BenchError(f"{other.path}: --compare: no readable signals.csv ({error})") from error
    try:
        scenario = str(read_summary(other.summary_path).get("scenario", other.name))
    except (RecordingError, OSError):
        scenario = other.name
    ours = data.signals
    columns = [c for c in OVERLAID if signals.has(c) and (ours is None or ours.has(c))]
    series = {name: signals.column(name).tolist() for name in ("t_s", *columns)}
    metrics: dict[str, float] = {}
    for name in PEAKS:
        if name in columns:
            if ours is not None and ours.rows:
                metrics[f"peak {name}, this run"] = float(np.nanmax(ours.column(name)))
            metrics[f"peak {name}, {scenario}"] = float(np.nanmax(signals.column(name)))
    if data.summary is None:
        data.summary = {}
    if isinstance(data.summary.get("comparison"), dict):
        data.notes.append("the run's own comparison is replaced by --compare on this page")
    data.summary["comparison"] = {
        "label": scenario if scenario == other.name else f"{scenario} ({other.name})",
        "metrics": metrics,
        "series": series,
    }
