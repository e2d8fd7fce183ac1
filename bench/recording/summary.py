"""``summary.json``: the run's verdict and statistics, written atomically, checked on write.

Schema (keys beyond these are kept as they are)::

    verdict       "pass" | "fail" | "interrupted"
    scenario      str                       scenario name
    mode          str                       "lockstep" | "realtime"
    sim_time_s    float                     simulated time reached
    wall_time_s   float                     wall time taken
    timing        {"lateness_us": {p50, p99, max[, n]}, "overruns": int}
    latency_us    {LINK: {p50, p99, max, n}}   AHRS sample sent to command received
    events        [{t_s, kind, lane, signal, reason, ...}]   (as in events.jsonl)
    transients    [{t_s, event, peak_delta_surface_deg, peak_delta_q_dps, peak_delta_nz_g,
                    reference, vs_reference_surface_deg, vs_reference_q_dps, vs_reference_nz_g,
                    within_limits}]   peak_delta_*: from the pre-event state; vs_reference_*:
                  from the run without its faults ("no_fault_replay"), else null
                  ("pre_event_state"), see bench.fcc.transients
    criteria      [{name, value, limit, passed}]
  optional:
    cpu_time_s    float                     CPU time of the bench process over the loop
    latency_applied_us  {LINK: {p50, p99, max, n}}   AHRS sample sent to command applied by the
                  redundancy manager (CAN lanes)
    latency_hist  {LINK: {"bin_edges_us": [e0..eN], "counts": [c1..cN]}}   (stats.histogram())
    comparison    {"label": str, "metrics": {name: number},
                   "series": {"t_s": [...], "<column>": [...]}}   e.g. the run without SAS;
                  the report overlays ``series`` columns on the matching responses.

Non-finite numbers are written as ``null``; numpy values and records (msgspec Structs) are
converted.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from bench.recording.atomic import write_text_atomic
from bench.recording.errors import SummaryError
from bench.recording.jsonable import to_jsonable

VERDICTS = ("pass", "fail", "interrupted", "refused")
REQUIRED_SUMMARY_KEYS = (
    "verdict",
    "scenario",
    "mode",
    "sim_time_s",
    "wall_time_s",
    "timing",
    "latency_us",
    "events",
    "transients",
    "criteria",
)
_LIST_KEYS = ("events", "transients", "criteria")


def check_summary(summary: Mapping[str, Any]) -> None:
    """Raise :class:`SummaryError` naming the first key that breaks the schema above."""
    missing = [key for key in REQUIRED_SUMMARY_KEYS if key not in summary]
    if missing:
        raise SummaryError(f"summary misses required keys: {', '.join(missing)}")
    if summary["verdict"] not in VERDICTS:
        raise SummaryError(f"summary verdict {summary['verdict']!r} is not one of {VERDICTS}")
    timing = summary["timing"]
    if not isinstance(timing, Mapping) or not {"lateness_us", "overruns"} <= set(timing):
        raise SummaryError("summary timing must hold 'lateness_us' and 'overruns'")
    for key in ("latency_us", "latency_applied_us"):
        if not isinstance(summary.get(key, {}), Mapping):
            raise SummaryError(f"summary {key} must map link names to statistics")
    for key in _LIST_KEYS:
        if not isinstance(summary[key], list | tuple):
            raise SummaryError(f"summary {key} must be a list")
    histograms = summary.get("latency_hist") or {}
    if not isinstance(histograms, Mapping):
        raise SummaryError("summary latency_hist must map link names to histograms")
    for link, hist in histograms.items():
        if not isinstance(hist, Mapping):
            raise SummaryError(f"summary latency_hist.{link} must hold bin_edges_us and counts")
        edges, counts = hist.get("bin_edges_us", []), hist.get("counts", [])
        if len(edges) != (len(counts) + 1 if counts else 0):
            raise SummaryError(
                f"summary latency_hist.{link}: {len(edges)} bin edges for {len(counts)} counts"
            )


def write_summary(path: Path, summary: Mapping[str, Any]) -> Path:
    """Check ``summary`` and write it to ``path`` atomically (old file intact on failure)."""
    check_summary(summary)
    text = json.dumps(to_jsonable(summary), indent=2, allow_nan=False) + "\n"
    return write_text_atomic(path, text)


def read_summary(path: Path) -> dict[str, Any]:
    """The summary dict of ``path``; :class:`SummaryError` if it is not a JSON object."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except ValueError as error:  # JSONDecodeError, UnicodeDecodeError
        raise SummaryError(f"{path}: not valid JSON: {error}") from error
    if not isinstance(data, dict):
        raise SummaryError(f"{path}: expected a JSON object, got {type(data).__name__}")
    return data
