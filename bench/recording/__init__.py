"""Writers and readers of a run folder: ``signals.csv``, ``events.jsonl``, ``summary.json``.

Typical use from the runner::

    folder = RunFolder.create(scenario.name, out=args.out)
    recorder = RunRecorder(folder, columns)
    try:
        for ...:
            recorder.append_row(values)
            recorder.event(t, "lane_failed", lane="B", signal="q", reason="miscompare")
    finally:
        recorder.write_summary(summary)   # verdict "interrupted" when cut short
        recorder.close()
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from links.lazy_exports import lazy_exports

if TYPE_CHECKING:
    from bench.recording.atomic import write_bytes_atomic, write_text_atomic
    from bench.recording.errors import (
        RecorderClosedError,
        RecordingError,
        RunFolderError,
        RunFolderNotFoundError,
        SignalSchemaError,
        SummaryError,
    )
    from bench.recording.events import EVENT_KEYS, EventWriter, make_event
    from bench.recording.folder import RunFolder
    from bench.recording.readers import EventLog, SignalTable, read_events, read_signals
    from bench.recording.recorder import RunRecorder
    from bench.recording.signals import (
        REQUIRED_SIGNAL_COLUMNS,
        SignalWriter,
        check_columns,
        voted_columns,
    )
    from bench.recording.stats import HistogramDict, PercentileDict, PercentileStats, histogram
    from bench.recording.summary import (
        REQUIRED_SUMMARY_KEYS,
        VERDICTS,
        check_summary,
        read_summary,
        write_summary,
    )

__getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "bench.recording.atomic": (
            "write_bytes_atomic",
            "write_text_atomic",
        ),
        "bench.recording.errors": (
            "RecorderClosedError",
            "RecordingError",
            "RunFolderError",
            "RunFolderNotFoundError",
            "SignalSchemaError",
            "SummaryError",
        ),
        "bench.recording.events": (
            "EVENT_KEYS",
            "EventWriter",
            "make_event",
        ),
        "bench.recording.folder": ("RunFolder",),
        "bench.recording.readers": (
            "EventLog",
            "SignalTable",
            "read_events",
            "read_signals",
        ),
        "bench.recording.recorder": ("RunRecorder",),
        "bench.recording.signals": (
            "REQUIRED_SIGNAL_COLUMNS",
            "SignalWriter",
            "check_columns",
            "voted_columns",
        ),
        "bench.recording.stats": (
            "HistogramDict",
            "PercentileDict",
            "PercentileStats",
            "histogram",
        ),
        "bench.recording.summary": (
            "REQUIRED_SUMMARY_KEYS",
            "VERDICTS",
            "check_summary",
            "read_summary",
            "write_summary",
        ),
    },
)

__all__ = [
    "EVENT_KEYS",
    "REQUIRED_SIGNAL_COLUMNS",
    "REQUIRED_SUMMARY_KEYS",
    "VERDICTS",
    "EventLog",
    "EventWriter",
    "HistogramDict",
    "PercentileDict",
    "PercentileStats",
    "RecorderClosedError",
    "RecordingError",
    "RunFolder",
    "RunFolderError",
    "RunFolderNotFoundError",
    "RunRecorder",
    "SignalSchemaError",
    "SignalTable",
    "SignalWriter",
    "SummaryError",
    "check_columns",
    "check_summary",
    "histogram",
    "make_event",
    "read_events",
    "read_signals",
    "read_summary",
    "voted_columns",
    "write_bytes_atomic",
    "write_summary",
    "write_text_atomic",
]
