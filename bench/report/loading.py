"""Loading a run folder for the report, tolerating missing, short or damaged files.

Whatever cannot be read becomes a note shown at the top of the page instead of an error, so a
report can be built from any run, including one that was killed.
"""

from __future__ import annotations

from typing import Any

import msgspec

from bench.recording import (
    RecordingError,
    RunFolder,
    SignalTable,
    read_events,
    read_signals,
    read_summary,
)


class RunData(msgspec.Struct):
    """What the report could read from one run folder, and notes on what it could not."""

    folder: RunFolder
    summary: dict[str, Any] | None = None
    signals: SignalTable | None = None
    events: list[dict[str, Any]] = msgspec.field(default_factory=list)
    notes: list[str] = msgspec.field(default_factory=list)

    def section(self, key: str) -> Any:
        """One key of the summary, ``None`` when there is no summary or no such key."""
        return None if self.summary is None else self.summary.get(key)


def load_run(folder: RunFolder) -> RunData:
    """Read ``summary.json``, ``signals.csv`` and ``events.jsonl``, noting every problem."""
    data = RunData(folder=folder)
    try:
        data.summary = read_summary(folder.summary_path)
    except FileNotFoundError:
        data.notes.append("summary.json is missing: no verdict, criteria, timing or latency.")
    except (RecordingError, OSError) as error:
        data.notes.append(f"summary.json could not be read: {error}")

    try:
        data.signals = read_signals(folder.signals_path)
    except FileNotFoundError:
        data.notes.append("signals.csv is missing: no time plots.")
    except (RecordingError, OSError, UnicodeDecodeError) as error:
        data.notes.append(f"signals.csv could not be read: {error}")
    else:
        if data.signals.dropped_lines:
            data.notes.append("signals.csv ends in a partial line (run cut short); it was skipped.")
        if data.signals.rows < 2:
            data.notes.append(f"signals.csv holds {data.signals.rows} row(s): too short to plot.")

    try:
        log = read_events(folder.events_path)
    except FileNotFoundError:
        data.notes.append("events.jsonl is missing: events are taken from summary.json.")
        data.events = _summary_events(data.summary)
    except OSError as error:
        data.notes.append(f"events.jsonl could not be read: {error}")
        data.events = _summary_events(data.summary)
    else:
        data.events = log.events
        if log.dropped_lines:
            lines = ", ".join(str(number) for number in log.dropped_lines)
            data.notes.append(f"events.jsonl: lines {lines} are not JSON objects; skipped.")
    return data


def _summary_events(summary: dict[str, Any] | None) -> list[dict[str, Any]]:
    events = [] if summary is None else summary.get("events") or []
    return [event for event in events if isinstance(event, dict)]
