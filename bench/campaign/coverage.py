"""What the report shows, worked out from the rows: the coverage matrix and false alarms.

Kept apart from the HTML so a test can check the report's figures against the rows.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

import msgspec

OUTCOMES = ("detected", "undetected", "unexpected", "error")
CONFIDENCE = 0.95


def outcome(row: Mapping[str, Any]) -> str:
    """A faulted run's cell category: ``error``; ``unexpected`` (not what was expected);
    else ``detected`` or ``undetected``."""
    if row["verdict"] == "error":
        return "error"
    if row["expected"] is not True:
        return "unexpected"
    return "detected" if row["detected"] else "undetected"


class CoverageMatrix(msgspec.Struct):
    """Fault kind x (lane, signal): how many runs of each outcome."""

    kinds: list[str] = msgspec.field(default_factory=list)
    columns: list[tuple[str, str]] = msgspec.field(default_factory=list)
    cells: dict[tuple[str, str, str], dict[str, int]] = msgspec.field(default_factory=dict)

    def cell(self, kind: str, lane: str, signal: str) -> dict[str, int]:
        """The counts of one cell (zeros where no run was)."""
        return self.cells.get((kind, lane, signal), dict.fromkeys(OUTCOMES, 0))


def coverage_matrix(rows: Iterable[Mapping[str, Any]]) -> CoverageMatrix:
    """The matrix of the faulted runs (by their first fault), kinds and columns sorted."""
    matrix = CoverageMatrix()
    for row in rows:
        kind = row.get("fault_kind") or ""
        if not kind:
            continue
        key = (kind, str(row["fault_lane"]), str(row["fault_signal"]))
        counts = matrix.cells.setdefault(key, dict.fromkeys(OUTCOMES, 0))
        counts[outcome(row)] += 1
    matrix.kinds = sorted({key[0] for key in matrix.cells})
    matrix.columns = sorted({(key[1], key[2]) for key in matrix.cells})
    return matrix


class FalseAlarms(msgspec.Struct, frozen=True):
    """Healthy runs (no fault scheduled) with a failure event: count, runs, upper bound."""

    alarms: int
    runs: int
    upper_bound: float | None

    def describe(self) -> str:
        """One line for the report and the README."""
        if self.runs == 0:
            return "no healthy runs (every run had a fault)"
        return (
            f"{self.alarms} false alarm(s) in {self.runs} healthy runs: rate below "
            f"{self.upper_bound:.3g} at {CONFIDENCE:.0%} confidence (one-sided Clopper-Pearson; "
            f"3/n = {3 / self.runs:.3g})"
        )


def false_alarms(rows: Iterable[Mapping[str, Any]]) -> FalseAlarms:
    """The false-alarm estimate of the healthy runs that finished."""
    healthy = [row for row in rows if not row.get("fault_kind") and row["verdict"] != "error"]
    alarms = sum(1 for row in healthy if row["failure_events"])
    if not healthy:
        return FalseAlarms(0, 0, None)
    return FalseAlarms(alarms, len(healthy), rate_upper_bound(alarms, len(healthy)))


def rate_upper_bound(events: int, runs: int, confidence: float = CONFIDENCE) -> float:
    """The one-sided Clopper-Pearson upper bound of a rate seen ``events`` times in ``runs``
    (``1 - (1 - confidence) ** (1 / runs)``, about 3/n, when none was seen)."""
    from scipy.stats import beta

    if events >= runs:
        return 1.0
    return float(beta.ppf(confidence, events + 1, runs - events))
