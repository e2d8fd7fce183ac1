"""The campaign folder: ``campaign.json``, ``runs.csv``, ``runs.jsonl``, kept run folders.

``runs.jsonl`` is the exact record (one JSON object per run, the row as the worker made it)
and what ``--resume`` and the report read; ``runs.csv`` is the same rows for a spreadsheet
(lists and tables as JSON text). Each row goes to both as it arrives, flushed and fsynced,
so an interrupted campaign keeps every finished run; ``--resume`` rewrites ``runs.csv`` from
``runs.jsonl`` before appending (a run that was between the two writes is not lost or
doubled). Kept runs are ``runs/<index>-<run_id>/``: the run's summary, signals and events,
and its ``scenario.toml`` and ``aircraft.toml`` (``hilbench run runs/.../scenario.toml``
flies it again).
"""

from __future__ import annotations

import csv
import io
import json
import os
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import IO, Any

import msgspec

from bench.campaign.errors import CampaignError
from bench.recording.atomic import write_text_atomic
from bench.recording.jsonable import to_jsonable

CAMPAIGN_FILE = "campaign.json"
ROWS_CSV = "runs.csv"
ROWS_JSONL = "runs.jsonl"
RUNS_DIR = "runs"
REPORT_FILE = "report.html"


def csv_cell(value: Any) -> str:
    """A row value as a CSV cell: strings as they are, ``None`` empty, the rest JSON."""
    if value is None:
        return ""
    if isinstance(value, str):
        return value
    return json.dumps(to_jsonable(value), allow_nan=False)


def read_rows(path: Path) -> list[dict[str, Any]]:
    """The complete rows of a ``runs.jsonl`` (a torn last line is dropped)."""
    if not path.is_file():
        return []
    rows: list[dict[str, Any]] = []
    for line in path.read_text(encoding="utf-8").split("\n"):
        if not line:
            continue
        try:
            rows.append(json.loads(line))
        except json.JSONDecodeError:
            break  # written up to here: an interrupted last line
    return rows


class CampaignFolder(msgspec.Struct):
    """An open campaign folder; rows are appended with :meth:`append` (see the module)."""

    path: Path
    columns: tuple[str, ...]
    _jsonl: IO[str]
    _csv_file: IO[str]
    _csv: Any

    @classmethod
    def open(
        cls, path: Path, columns: Sequence[str], *, resume: bool
    ) -> tuple[CampaignFolder, list[dict[str, Any]]]:
        """Create ``path`` (refused when it holds a campaign, unless ``resume``) or reopen
        it; returns the folder and the rows already there."""
        existing = cls.existing_rows(path, resume=resume)
        try:
            (path / RUNS_DIR).mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise CampaignError(path, "--out", f"cannot create: {error.strerror}") from error
        jsonl_text = "".join(json.dumps(row, allow_nan=False) + "\n" for row in existing)
        write_text_atomic(path / ROWS_JSONL, jsonl_text)
        write_text_atomic(path / ROWS_CSV, _csv_text(columns, existing))
        jsonl = (path / ROWS_JSONL).open("a", encoding="utf-8")
        csv_file = (path / ROWS_CSV).open("a", encoding="utf-8", newline="")
        return cls(path, tuple(columns), jsonl, csv_file, csv.writer(csv_file)), existing

    @staticmethod
    def existing_rows(path: Path, *, resume: bool) -> list[dict[str, Any]]:
        """The rows already in ``path`` to resume from; ``CampaignError`` when there is
        nothing to resume, or (not resuming) when the folder is not empty. Creates nothing."""
        if resume:
            if not (path / ROWS_JSONL).is_file():
                raise CampaignError(path, "--resume", f"no {ROWS_JSONL} in {path} to resume")
            return read_rows(path / ROWS_JSONL)
        if path.exists() and any(path.iterdir()):
            raise CampaignError(
                path, "--out", "folder is not empty (--resume continues the campaign there)"
            )
        return []

    def append(self, row: dict[str, Any], files: dict[str, bytes]) -> dict[str, Any]:
        """Record one finished run: its kept folder first, then the row, flushed and synced;
        returns the row as recorded (strict JSON values: non-finite numbers are ``None``)."""
        if files:
            run_dir = self.run_dir(row)
            run_dir.mkdir(parents=True, exist_ok=True)
            for name, data in files.items():
                (run_dir / name).write_bytes(data)
        clean = to_jsonable(row)
        self._jsonl.write(json.dumps(clean, allow_nan=False) + "\n")
        _sync(self._jsonl)
        self._csv.writerow([csv_cell(clean.get(column)) for column in self.columns])
        _sync(self._csv_file)
        return dict(clean)

    def run_dir(self, row: dict[str, Any]) -> Path:
        """Where a kept run's folder goes."""
        return self.path / RUNS_DIR / f"{row['index']:05d}-{row['run_id']}"

    def write_campaign(self, record: dict[str, Any]) -> None:
        """``campaign.json`` (atomic; written at the start and again at the end)."""
        text = json.dumps(to_jsonable(record), indent=2, allow_nan=False) + "\n"
        write_text_atomic(self.path / CAMPAIGN_FILE, text)

    def close(self) -> None:
        """Close both row files (synced at every row already)."""
        self._jsonl.close()
        self._csv_file.close()


def _sync(handle: IO[str]) -> None:
    handle.flush()
    os.fsync(handle.fileno())


def _csv_text(columns: Sequence[str], rows: Iterable[dict[str, Any]]) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer)
    writer.writerow(columns)
    for row in rows:
        writer.writerow([csv_cell(row.get(column)) for column in columns])
    return buffer.getvalue()
