"""One row of the benchmark table, the machine it ran on, and the table as text or JSON."""

from __future__ import annotations

import datetime
import math
import os
import platform
import sys
import time
from collections.abc import Sequence
from typing import Any

import msgspec
from msgspec.structs import asdict

OK = "ok"


class BenchRow(msgspec.Struct, frozen=True):
    """A bench figure next to its same-run baseline; ``ratio`` is bench / baseline.

    ``met`` is ``None`` when the issue gives no target; ``status`` is ``"ok"`` or says why the
    row was skipped (its figures are then ``None``).
    """

    name: str
    unit: str
    bench: float | None
    baseline: float | None = None
    baseline_name: str = ""
    target: str = ""
    met: bool | None = None
    note: str = ""
    status: str = OK

    @property
    def ratio(self) -> float | None:
        """bench / baseline, when both exist and the baseline is not zero."""
        if self.bench is None or self.baseline is None or self.baseline == 0.0:
            return None
        return self.bench / self.baseline

    def to_dict(self) -> dict[str, Any]:
        """The row as JSON-ready values (with its ratio)."""
        return {**asdict(self), "ratio": self.ratio}


def skipped(name: str, unit: str, reason: str) -> BenchRow:
    """A row that could not be measured here, saying why."""
    return BenchRow(name, unit, None, status=f"skipped: {reason}")


def finite(value: float) -> float:
    """``value``, or a ValueError if it is NaN or infinite (a broken measurement)."""
    if not math.isfinite(value):
        raise ValueError(f"non-finite measurement {value!r}")
    return value


HOST_SPEED_ADDITIONS = 10_000_000


def host_speed_s() -> float:
    """Seconds this host takes for a fixed pure-Python workload (10 M additions in a loop):
    the machine's speed at the moment, so that tables of different days compare."""
    start = time.perf_counter()
    total = 0
    for value in range(HOST_SPEED_ADDITIONS):
        total += value
    elapsed = time.perf_counter() - start
    assert total == HOST_SPEED_ADDITIONS * (HOST_SPEED_ADDITIONS - 1) // 2
    return elapsed


def machine_info(host_speed: tuple[float, float] | None = None) -> dict[str, str]:
    """Cores, Python version, platform and date of this run, and the host's speed before
    and after it (``host_speed_s``) when measured."""
    info = {
        "cores": str(os.cpu_count() or 0),
        "python": sys.version.split()[0],
        "platform": platform.platform(),
        "date": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC"),
    }
    if host_speed is not None:
        before, after = host_speed
        info["host_speed"] = (
            f"10 M pure-Python additions in {before:.2f} s before the run, {after:.2f} s after"
        )
    return info


def _fmt(value: float | None) -> str:
    if value is None:
        return "-"
    magnitude = abs(value)
    if magnitude >= 1e4:
        return f"{value:,.0f}"
    if magnitude >= 100:
        return f"{value:.0f}"
    if magnitude >= 1:
        return f"{value:.2f}"
    return f"{value:.3g}"


def _met(row: BenchRow) -> str:
    if row.status != OK:
        return row.status
    if row.met is None:
        return "-"
    return "yes" if row.met else "NO"


def render_table(rows: Sequence[BenchRow], machine: dict[str, str]) -> str:
    """The rows as a markdown table, headed by the machine it was measured on."""
    lines = [
        f"Machine: {machine['cores']} cores, Python {machine['python']}, "
        f"{machine['platform']}, {machine['date']}"
        + (f"; host speed: {machine['host_speed']}" if "host_speed" in machine else ""),
        "",
        "| benchmark | unit | bench | baseline | ratio | target | met | notes |",
        "|---|---|---:|---:|---:|---|---|---|",
    ]
    for row in rows:
        baseline = _fmt(row.baseline)
        if row.baseline_name and row.baseline is not None:
            baseline = f"{baseline} ({row.baseline_name})"
        lines.append(
            f"| {row.name} | {row.unit} | {_fmt(row.bench)} | {baseline} | {_fmt(row.ratio)} "
            f"| {row.target or '-'} | {_met(row)} | {row.note} |"
        )
    return "\n".join(lines)
