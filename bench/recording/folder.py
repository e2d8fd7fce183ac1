"""The run folder: where it goes, how it is named, and the path of every file in it.

Default location ``<base_dir>/<scenario>-<YYYYmmdd-HHMMSS>`` with ``-1``, ``-2``, ... added when
that name is taken (created race-free with ``mkdir``); or an explicit folder (``--out DIR``),
created with its parents, refused when it already holds files unless ``overwrite=True``, which
removes the previous run's artefacts so a stale verdict can never survive a new run.

Files: ``summary.json``, ``signals.csv``, ``events.jsonl``, ``run.mcap``, ``report.html``,
report plots ``plot-<name>.png``, ``mavlink.tlog`` and one CAN log per bus ``can-<bus>.<fmt>``
(any python-can logger suffix: ``asc``, ``blf``, ``log``, ``csv``, ``trc``, ``mf4``, ...
optionally ``.gz``), written by the links themselves.
"""

from __future__ import annotations

import re
from datetime import datetime
from pathlib import Path

import msgspec

from bench.recording.errors import RunFolderError, RunFolderNotFoundError

DEFAULT_BASE_DIR = Path("runs")
SUMMARY_FILE = "summary.json"
SIGNALS_FILE = "signals.csv"
EVENTS_FILE = "events.jsonl"
REPORT_FILE = "report.html"
TLOG_FILE = "mavlink.tlog"
MCAP_FILE = "run.mcap"
PLOT_PATTERN = "plot-*.png"
CAN_LOG_PATTERN = "can-*"
TIMESTAMP_FORMAT = "%Y%m%d-%H%M%S"
_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*\Z")
_FORMAT = re.compile(r"[a-z0-9]+(\.[a-z0-9]+)?\Z")
_MAX_SUFFIX = 10_000


def _check_name(what: str, name: str, where: Path) -> str:
    if not _NAME.match(name):
        raise RunFolderError(
            where, f"{what} {name!r} must be letters, digits, '_', '.' or '-' (no path separators)"
        )
    return name


class RunFolder(msgspec.Struct, frozen=True):
    """A run folder that exists on disk, with the paths of the files a run writes into it."""

    path: Path

    @classmethod
    def create(
        cls,
        scenario: str,
        *,
        base_dir: Path = DEFAULT_BASE_DIR,
        out: Path | None = None,
        overwrite: bool = False,
        now: datetime | None = None,
    ) -> RunFolder:
        """Make the folder for a new run of ``scenario``: ``out`` if given, else a fresh name.

        ``now`` fixes the timestamp of the default name (the local time when ``None``).
        """
        if out is not None:
            return cls._explicit(Path(out), overwrite=overwrite)
        _check_name("scenario name", scenario, base_dir)
        stamp = (now or datetime.now()).strftime(TIMESTAMP_FORMAT)
        stem = f"{scenario}-{stamp}"
        try:
            base_dir.mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise RunFolderError(base_dir, f"cannot create the base folder: {error}") from error
        for number in range(_MAX_SUFFIX):
            candidate = base_dir / (stem if number == 0 else f"{stem}-{number}")
            try:
                candidate.mkdir()
            except FileExistsError:
                continue
            except OSError as error:
                raise RunFolderError(candidate, f"cannot create: {error}") from error
            return cls(candidate)
        raise RunFolderError(base_dir / stem, f"{_MAX_SUFFIX} folders of that name exist")

    @classmethod
    def _explicit(cls, path: Path, *, overwrite: bool) -> RunFolder:
        if path.exists() and not path.is_dir():
            raise RunFolderError(path, "exists and is not a directory")
        if path.is_dir() and any(path.iterdir()):
            if not overwrite:
                raise RunFolderError(
                    path, "exists and is not empty; choose another folder or allow overwriting"
                )
            folder = cls(path)
            folder.remove_artefacts()
            return folder
        try:
            path.mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise RunFolderError(path, f"cannot create: {error}") from error
        return cls(path)

    @classmethod
    def open(cls, path: Path) -> RunFolder:
        """An existing run folder (for the report); :class:`RunFolderNotFoundError` if absent."""
        path = Path(path)
        if not path.is_dir():
            problem = "is not a directory" if path.exists() else "does not exist"
            raise RunFolderNotFoundError(path, problem)
        return cls(path)

    @property
    def name(self) -> str:
        """The folder's own name (used as the run name, e.g. on zenoh)."""
        return self.path.name

    @property
    def summary_path(self) -> Path:
        """``summary.json``."""
        return self.path / SUMMARY_FILE

    @property
    def signals_path(self) -> Path:
        """``signals.csv``."""
        return self.path / SIGNALS_FILE

    @property
    def events_path(self) -> Path:
        """``events.jsonl``."""
        return self.path / EVENTS_FILE

    @property
    def report_path(self) -> Path:
        """``report.html``."""
        return self.path / REPORT_FILE

    @property
    def tlog_path(self) -> Path:
        """``mavlink.tlog`` (written by the MAVLink link)."""
        return self.path / TLOG_FILE

    def can_log_path(self, bus: str | int, fmt: str = "asc") -> Path:
        """``can-<bus>.<fmt>``: the CAN log of one bus in a python-can logger format."""
        bus_name = _check_name("CAN bus name", str(bus), self.path)
        if not _FORMAT.match(fmt):
            raise RunFolderError(self.path, f"CAN log format {fmt!r} is not a file suffix")
        return self.path / f"can-{bus_name}.{fmt}"

    def plot_path(self, name: str) -> Path:
        """``plot-<name>.png``: one report plot."""
        return self.path / f"plot-{_check_name('plot name', name, self.path)}.png"

    def plot_paths(self) -> list[Path]:
        """Every report plot in the folder, sorted."""
        return sorted(self.path.glob(PLOT_PATTERN))

    def can_log_paths(self) -> list[Path]:
        """Every CAN log in the folder, sorted."""
        return sorted(self.path.glob(CAN_LOG_PATTERN))

    def remove_artefacts(self) -> None:
        """Delete the files a run or a report writes (other files in the folder stay)."""
        fixed = (SUMMARY_FILE, SIGNALS_FILE, EVENTS_FILE, REPORT_FILE, TLOG_FILE, MCAP_FILE)
        for path in [self.path / name for name in fixed] + self.plot_paths() + self.can_log_paths():
            if path.is_file():
                path.unlink()
