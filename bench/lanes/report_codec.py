"""A lane's ``MonitorReport`` and voted rates as JSON and back, for its health reports."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from bench.errors import BenchError
from bench.fcc.monitors import Disagreement, Failure, Miscompare, MonitorReport


class ReportDecodeError(BenchError, ValueError):
    """A lane health report whose ``report`` object is not a MonitorReport."""


def report_to_dict(report: MonitorReport) -> dict[str, Any]:
    """JSON-able form of ``report`` (lists of objects, ``failed`` sorted)."""
    return {
        "suspects": [
            {"lane": s.lane, "signal": s.signal, "count": s.count} for s in report.suspects
        ],
        "failures": [
            {"lane": f.lane, "signal": f.signal, "reason": f.reason} for f in report.failures
        ],
        "failed": sorted(report.failed),
        "disagreements": [
            {"lanes": list(d.lanes), "signal": d.signal, "reason": d.reason}
            for d in report.disagreements
        ],
    }


def report_from_dict(data: Mapping[str, Any]) -> MonitorReport:
    """The ``MonitorReport`` of :func:`report_to_dict`'s output; ReportDecodeError if malformed."""
    try:
        return MonitorReport(
            suspects=tuple(
                Miscompare(str(s["lane"]), str(s["signal"]), int(s["count"]))
                for s in data["suspects"]
            ),
            failures=tuple(
                Failure(str(f["lane"]), str(f["signal"]), str(f["reason"]))
                for f in data["failures"]
            ),
            failed=frozenset(str(lane) for lane in data["failed"]),
            disagreements=tuple(
                Disagreement(
                    tuple(str(lane) for lane in d["lanes"]), str(d["signal"]), str(d["reason"])
                )
                for d in data["disagreements"]
            ),
        )
    except (KeyError, TypeError, ValueError) as error:
        raise ReportDecodeError(f"lane monitor report {dict(data)!r}: {error}") from error


VOTED_SIGNALS = ("p", "q", "r")
"""The body rates a lane votes (rad/s), in the order of its health report's ``voted``."""


def voted_from_dict(data: object) -> dict[str, float | None]:
    """``{"p": .., "q": .., "r": ..}`` of finite floats or None; ReportDecodeError otherwise."""
    if not isinstance(data, Mapping) or set(data) != set(VOTED_SIGNALS):
        raise ReportDecodeError(f"lane voted rates {data!r}: need exactly {VOTED_SIGNALS}")
    voted: dict[str, float | None] = {}
    for signal in VOTED_SIGNALS:
        value = data[signal]
        if value is None:
            voted[signal] = None
        elif (
            isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
        ):
            voted[signal] = float(value)
        else:
            raise ReportDecodeError(f"lane voted rate {signal} = {value!r}: not a finite number")
    return voted
