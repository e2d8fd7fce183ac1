"""The runner's one-stop writer of a run folder: signals, events and the summary."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from types import TracebackType
from typing import Any, Protocol

from bench.recording.errors import SignalSchemaError
from bench.recording.events import EventWriter, make_event
from bench.recording.folder import RunFolder
from bench.recording.signals import (
    DEFAULT_CHUNK_ROWS,
    REQUIRED_SIGNAL_COLUMNS,
    FloatRow,
    SignalWriter,
)
from bench.recording.summary import write_summary


class RecordMirror(Protocol):
    """Also gets every row and event as written (the MCAP recording process)."""

    def row(self, values: FloatRow) -> None: ...

    def event(self, record: Mapping[str, Any]) -> None: ...


class RunRecorder:
    """Writes ``signals.csv``, ``events.jsonl`` and ``summary.json`` into a :class:`RunFolder`.

    Made for a synchronous loop: :meth:`append_row` only formats and buffers; :meth:`event`
    goes to the OS at once. Call :meth:`close` in a ``finally`` (or use ``with``): it flushes,
    fsyncs (unless ``durable=False``, for a folder thrown away at once) and closes both files,
    and is harmless to repeat. :meth:`write_summary` works before or after :meth:`close`.
    """

    def __init__(
        self,
        folder: RunFolder,
        columns: Sequence[str],
        *,
        chunk_rows: int = DEFAULT_CHUNK_ROWS,
        mirror: RecordMirror | None = None,
        durable: bool = True,
    ) -> None:
        self._mirror = mirror
        missing = [name for name in REQUIRED_SIGNAL_COLUMNS if name not in columns]
        if missing:
            raise SignalSchemaError(f"signal columns miss required ones: {', '.join(missing)}")
        self.folder = folder
        self._signals = SignalWriter(
            folder.signals_path, columns, chunk_rows=chunk_rows, durable=durable
        )
        try:
            self._events = EventWriter(folder.events_path, durable=durable)
        except BaseException:
            self._signals.close()
            raise

    @property
    def columns(self) -> tuple[str, ...]:
        """The signal columns, in row order."""
        return self._signals.columns

    @property
    def rows(self) -> int:
        """Rows appended so far."""
        return self._signals.rows

    @property
    def events(self) -> list[dict[str, Any]]:
        """Every event recorded so far, in order (for the summary's ``events``)."""
        return self._events.events

    @property
    def closed(self) -> bool:
        """True once :meth:`close` has run."""
        return self._signals.closed

    def append_row(self, values: FloatRow) -> None:
        """Append one row of ``signals.csv`` (one float per column, NaN when missing)."""
        self._signals.append_row(values)
        if self._mirror is not None:
            self._mirror.row(values)

    def event(
        self,
        t_s: float,
        kind: str,
        *,
        lane: str | None = None,
        signal: str | None = None,
        reason: str = "",
        **extra: Any,
    ) -> dict[str, Any]:
        """Record one event in ``events.jsonl`` now, and return the record as written."""
        record = make_event(t_s, kind, lane=lane, signal=signal, reason=reason, **extra)
        self._events.write(record)
        if self._mirror is not None:
            self._mirror.event(record)
        return record

    def flush(self) -> None:
        """Hand every buffered signal row to the OS."""
        self._signals.flush()

    def write_summary(self, summary: Mapping[str, Any]) -> Path:
        """Check and atomically write ``summary.json``; returns its path."""
        return write_summary(self.folder.summary_path, summary)

    def close(self) -> None:
        """Flush, fsync and close the signal and event files; closing twice is harmless."""
        try:
            self._signals.close()
        finally:
            self._events.close()

    def __enter__(self) -> RunRecorder:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()
