"""``signals.csv``: one row per recorded cycle, columns fixed up front, floats written exactly.

Format: a header line of column names (first ``t_s``), then one line per row of floats, each
the shortest text that reads back to the same float (msgspec's JSON numbers: ``0.00001``,
``2.5e-7``, ``1e16``, ``1.0``, where ``repr`` writes ``1e-05``, ``2.5e-07``, ``1e+16``; every
CSV reader and ``float()`` read both), so two identical runs give byte-identical files and a
reader gets the exact values back. A missing value (a lane that has no sample, a failed lane)
is written as ``nan``, an infinity as ``inf`` or ``-inf``. Lines end in ``\\n``.

Column naming: plant truth and surfaces in display units (``q_dps``, ``theta_deg``, ``nz_g``,
``eta_deg``, ``eta_cmd_deg``, ...); for each voted signal its lane values and the voted value as
``<signal>_A``, ``<signal>_B``, ``<signal>_C``, ``<signal>_voted`` (see :func:`voted_columns`);
optional ``<column>_nosas`` columns carry the same response without the SAS for the report's
with/without overlay.
"""

from __future__ import annotations

import csv
import io
import re
from collections.abc import Iterable, Sequence
from pathlib import Path

import msgspec
import numpy as np
from numpy.typing import NDArray

from bench.recording.errors import RecorderClosedError, SignalSchemaError
from bench.recording.linefile import LineFile

TIME_COLUMN = "t_s"
VOTED_SUFFIX = "voted"
NOSAS_SUFFIX = "nosas"
DEFAULT_LANES = ("A", "B", "C")
STATE_COLUMNS = (
    "q_dps",
    "theta_deg",
    "alpha_deg",
    "nz_g",
    "p_dps",
    "r_dps",
    "phi_deg",
    "beta_deg",
)
"""The aircraft's true state, in every run's ``signals.csv`` (and the MCAP ``/truth``)."""
SURFACE_POSITION_COLUMNS = ("eta_deg", "xi_deg", "zeta_deg")
SURFACE_COMMAND_COLUMNS = ("eta_cmd_deg", "xi_cmd_deg", "zeta_cmd_deg")
REQUIRED_SIGNAL_COLUMNS = (TIME_COLUMN, *STATE_COLUMNS, *SURFACE_POSITION_COLUMNS, "eta_cmd_deg")
"""Columns every run's ``signals.csv`` holds (the runner adds the voted-signal groups)."""

_COLUMN_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
_LANE_NAME = re.compile(r"[A-Z]\Z")
DEFAULT_CHUNK_ROWS = 256

FloatRow = Sequence[float] | NDArray[np.floating]


_NUMBERS = msgspec.json.Encoder()
"""Writes a list of floats as a JSON array: each the shortest text that reads back to it, in
about a twentieth of the time ``repr`` takes (1.7 against 35 us for a row of 37 floats)."""


def format_row(values: Iterable[float]) -> bytes:
    """One line of ``signals.csv`` (module docstring), its ``\\n`` included."""
    floats = [float(value) for value in values]
    text = _NUMBERS.encode(floats)
    if b"null" in text:  # JSON has no NaN nor infinity: those are said as Python says them
        return (
            b",".join(
                _NUMBERS.encode(value) if value - value == 0.0 else repr(value).encode()
                for value in floats
            )
            + b"\n"
        )
    return text[1:-1] + b"\n"


def voted_columns(signal: str, lanes: Iterable[str] = DEFAULT_LANES) -> tuple[str, ...]:
    """The column group of one voted signal: ``<signal>_<lane>`` per lane, then ``_voted``."""
    lane_names = tuple(lanes)
    for lane in lane_names:
        if not _LANE_NAME.match(lane):
            raise SignalSchemaError(f"lane name {lane!r} is not one capital letter")
    return (*(f"{signal}_{lane}" for lane in lane_names), f"{signal}_{VOTED_SUFFIX}")


def check_columns(columns: Sequence[str]) -> tuple[str, ...]:
    """Validate a column list (first ``t_s``, unique, plain identifiers) and return it."""
    names = tuple(columns)
    if not names or names[0] != TIME_COLUMN:
        raise SignalSchemaError(f"the first column must be {TIME_COLUMN!r}, got {names[:1]!r}")
    for name in names:
        if not isinstance(name, str) or not _COLUMN_NAME.match(name):
            raise SignalSchemaError(f"column name {name!r} is not a plain identifier")
    duplicates = sorted({name for name in names if names.count(name) > 1})
    if duplicates:
        raise SignalSchemaError(f"duplicate columns: {', '.join(duplicates)}")
    return names


class SignalWriter:
    """Buffered writer of ``signals.csv`` for the runner's synchronous loop.

    Rows are formatted on :meth:`append_row` and kept in memory; every ``chunk_rows`` rows (and
    on :meth:`flush`) they go to the OS in one write of whole lines. :meth:`close` writes the
    rest, fsyncs and closes; after an exception between appends, ``close()`` in a ``finally``
    still leaves every appended row in the file. Closing twice is harmless.
    """

    def __init__(
        self,
        path: Path,
        columns: Sequence[str],
        *,
        chunk_rows: int = DEFAULT_CHUNK_ROWS,
        durable: bool = True,
    ) -> None:
        if chunk_rows < 1:
            raise SignalSchemaError(f"chunk_rows must be at least 1, got {chunk_rows}")
        self.columns = check_columns(columns)
        self.path = path
        self._chunk_rows = chunk_rows
        self._pending: list[bytes] = []
        self._rows = 0
        self._file = LineFile(path, durable=durable)
        header = io.StringIO()
        csv.writer(header, lineterminator="\n").writerow(self.columns)
        self._file.write(header.getvalue().encode("ascii"))

    @property
    def rows(self) -> int:
        """Rows appended so far (written or still buffered)."""
        return self._rows

    @property
    def closed(self) -> bool:
        """True once :meth:`close` has run."""
        return self._file.closed

    def append_row(self, values: FloatRow) -> None:
        """Append one row: one float per column, in column order (NaN for a missing value)."""
        if self._file.closed:
            raise RecorderClosedError(f"{self.path} is closed")
        if len(values) != len(self.columns):
            raise SignalSchemaError(
                f"row has {len(values)} values for {len(self.columns)} columns of {self.path}"
            )
        items = values.tolist() if isinstance(values, np.ndarray) else values
        self._pending.append(format_row(items))
        self._rows += 1
        if len(self._pending) >= self._chunk_rows:
            self._write_pending()

    def flush(self) -> None:
        """Hand every buffered row to the OS (it survives a crash of this process)."""
        if not self._file.closed:
            self._write_pending()

    def close(self) -> None:
        """Write the buffered rows, fsync and close."""
        if self._file.closed:
            return
        try:
            self._write_pending()
        finally:
            self._file.close()

    def _write_pending(self) -> None:
        if self._pending:
            data = b"".join(self._pending)
            self._pending.clear()
            self._file.write(data)
