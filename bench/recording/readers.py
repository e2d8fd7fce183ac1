"""Readers of ``signals.csv`` and ``events.jsonl`` that tolerate a run cut short.

A file written by a run that was killed may end without its last newline or with a half line;
the readers drop such a tail and say so (``dropped_lines``) instead of failing.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any

import msgspec
import numpy as np
from numpy.typing import NDArray

from bench.recording.errors import SignalSchemaError
from bench.recording.signals import NOSAS_SUFFIX, TIME_COLUMN, VOTED_SUFFIX, check_columns


class SignalTable(msgspec.Struct, frozen=True):
    """The rows of ``signals.csv`` as a float array (``rows x columns``), NaN where empty."""

    columns: tuple[str, ...]
    data: NDArray[np.float64]
    dropped_lines: list[int] = msgspec.field(default_factory=list)

    @property
    def rows(self) -> int:
        """Number of complete rows read."""
        return int(self.data.shape[0])

    def has(self, name: str) -> bool:
        """True when the table has column ``name``."""
        return name in self.columns

    def column(self, name: str) -> NDArray[np.float64]:
        """One column by name (a view into :attr:`data`)."""
        try:
            index = self.columns.index(name)
        except ValueError as error:
            raise KeyError(f"signals have no column {name!r}") from error
        values: NDArray[np.float64] = self.data[:, index]
        return values

    @property
    def time(self) -> NDArray[np.float64]:
        """The ``t_s`` column."""
        return self.column(TIME_COLUMN)

    def voted_groups(self) -> dict[str, tuple[str, ...]]:
        """``{signal: (lane columns...)}`` for every ``<signal>_voted`` with its ``_X`` lanes."""
        groups: dict[str, tuple[str, ...]] = {}
        suffix = f"_{VOTED_SUFFIX}"
        for name in self.columns:
            if name.endswith(suffix):
                signal = name[: -len(suffix)]
                lanes = tuple(
                    column
                    for column in self.columns
                    if column.startswith(f"{signal}_")
                    and len(column) == len(signal) + 2
                    and column[-1].isupper()
                )
                groups[signal] = lanes
        return groups

    def nosas_columns(self) -> dict[str, str]:
        """``{column: column_nosas}`` for every response recorded without the SAS too."""
        suffix = f"_{NOSAS_SUFFIX}"
        return {
            name[: -len(suffix)]: name
            for name in self.columns
            if name.endswith(suffix) and name[: -len(suffix)] in self.columns
        }


def _cell(text: str) -> float:
    return float(text) if text.strip() else math.nan


def read_signals(path: Path) -> SignalTable:
    """Read ``signals.csv``; a last line without its newline is dropped, a bad row is an error."""
    with path.open(newline="", encoding="ascii") as file:
        lines = file.read().split("\n")
    tail = lines.pop()  # text after the last newline: "" when the file ends cleanly
    if not lines:
        raise SignalSchemaError(f"{path}: no complete header line")
    columns = check_columns(next(csv.reader([lines[0]])))
    rows: list[list[float]] = []
    for number, cells in enumerate(csv.reader(lines[1:]), start=2):
        try:
            if len(cells) != len(columns):
                raise ValueError(f"{len(cells)} fields for {len(columns)} columns")
            rows.append([_cell(cell) for cell in cells])
        except ValueError as error:
            raise SignalSchemaError(f"{path}: line {number}: {error}") from error
    data = np.array(rows, dtype=np.float64).reshape(len(rows), len(columns))
    dropped = [len(lines) + 1] if tail else []
    return SignalTable(columns=columns, data=data, dropped_lines=dropped)


class EventLog(msgspec.Struct, frozen=True):
    """The events of ``events.jsonl`` in file order, and the line numbers that did not parse."""

    events: list[dict[str, Any]]
    dropped_lines: list[int] = msgspec.field(default_factory=list)


def read_events(path: Path) -> EventLog:
    """Read ``events.jsonl``; lines that are not a JSON object are skipped and listed."""
    events: list[dict[str, Any]] = []
    dropped: list[int] = []
    with path.open(encoding="utf-8", errors="replace") as file:
        for number, line in enumerate(file, start=1):
            if not line.strip():
                continue
            try:
                record = json.loads(line)
            except json.JSONDecodeError:
                dropped.append(number)
                continue
            if isinstance(record, dict) and line.endswith("\n"):
                events.append(record)
            else:
                dropped.append(number)
    return EventLog(events=events, dropped_lines=dropped)
