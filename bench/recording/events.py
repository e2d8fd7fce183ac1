"""``events.jsonl``: one JSON object per line, written and handed to the OS on every event.

Each line has at least ``t_s`` (bench time, s), ``kind`` (e.g. ``"fault_injected"``,
``"lane_failed"``, ``"sas_disengaged"``), ``lane`` and ``signal`` (``null`` when not about one)
and ``reason`` (free text), in that order, then any extra keys the caller gives. Events are rare
and must never be lost, so there is no buffering beyond the line itself.
"""

from __future__ import annotations

import threading
from pathlib import Path
from typing import Any

from bench.recording.errors import RecorderClosedError
from bench.recording.jsonable import dumps_line, to_jsonable
from bench.recording.linefile import LineFile

EVENT_KEYS = ("t_s", "kind", "lane", "signal", "reason")


def make_event(
    t_s: float,
    kind: str,
    *,
    lane: str | None = None,
    signal: str | None = None,
    reason: str = "",
    **extra: Any,
) -> dict[str, Any]:
    """An event record: the fixed keys first, then ``extra`` (JSON-ready values)."""
    record: dict[str, Any] = {
        "t_s": float(t_s),
        "kind": kind,
        "lane": lane,
        "signal": signal,
        "reason": reason,
    }
    record.update(extra)
    result: dict[str, Any] = to_jsonable(record)
    return result


class EventWriter:
    """Appends event records to ``events.jsonl``; safe to call from more than one thread."""

    def __init__(self, path: Path, *, durable: bool = True) -> None:
        self.path = path
        self._lock = threading.Lock()
        self._events: list[dict[str, Any]] = []
        self._file = LineFile(path, durable=durable)

    @property
    def events(self) -> list[dict[str, Any]]:
        """Every event written so far, in order (a copy, for the summary)."""
        with self._lock:
            return list(self._events)

    @property
    def closed(self) -> bool:
        """True once :meth:`close` has run."""
        return self._file.closed

    def write(self, event: dict[str, Any]) -> None:
        """Write one event record (see :func:`make_event`) as one line."""
        line = (dumps_line(event) + "\n").encode("utf-8")
        with self._lock:
            if self._file.closed:
                raise RecorderClosedError(f"{self.path} is closed")
            self._file.write(line)
            self._events.append(event)

    def close(self) -> None:
        """Fsync and close; closing twice is harmless."""
        with self._lock:
            self._file.close()
