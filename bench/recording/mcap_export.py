"""``run.mcap`` built after the fact from a run folder's files (``hilbench export --mcap``).

What the files hold becomes the same messages a recording writes (the same code builds
them, ``bench.recording.mcap_channels``): ``signals.csv`` gives ``/truth``,
``/ahrs/<lane>``, ``/vote``, ``/surfaces`` (and ``/nosas``); ``events.jsonl`` gives
``/events``; ``summary.json``'s ``transients`` give ``/transients``; each lane's CAN log
(``can-<lane>.log``, else ``.asc``, else ``.blf``) gives ``/can/<lane>``. The monitor-tick
channels (``/timing``, ``/latency/<link>``, ``/lanes``, ``/fcc/<lane>``) are not in the
files, so an export has none of them.

CAN times: a recording takes them from the bench clock's time at the first cycle; an
export from the first frame of the logs. In lockstep both are 0; in real time the first
frame went out within a few microseconds of the first cycle's start.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator
from pathlib import Path

import msgspec

from bench.paths import configs_dir
from bench.recording.errors import RecordingError, RunFolderError
from bench.recording.folder import RunFolder
from bench.recording.mcap_channels import (
    CanDecoder,
    FrameClock,
    McapLayout,
    event_message,
    frame_time_us,
    transient_message,
)
from bench.recording.mcap_file import MCAP_FILE, McapFile
from bench.recording.readers import read_events, read_signals
from bench.recording.summary import read_summary
from links.can.idmap import ID_MAP_FILE_NAME, load_id_map


class ExportResult(msgspec.Struct, frozen=True):
    """What an export wrote: the file and its message count per source."""

    path: Path
    rows: int
    events: int
    transients: int
    frames: dict[str, int]


def _lanes_of(columns: tuple[str, ...]) -> tuple[str, ...]:
    """The lanes whose values the rows carry (``q_dps_<lane>`` columns, in order)."""
    return tuple(
        name.removeprefix("q_dps_")
        for name in columns
        if name.startswith("q_dps_") and len(name) == len("q_dps_") + 1 and name[-1].isupper()
    )


def _can_frames(path: Path) -> Iterator[tuple[int, int, int, bytes, bool]]:
    """(time us, id, dlc, data, rx) of every frame of one CAN log (python-can's reader)."""
    import can

    with can.LogReader(path) as reader:
        for frame in reader:
            yield (
                frame_time_us(frame.timestamp),
                frame.arbitration_id,
                frame.dlc,
                bytes(frame.data),
                frame.is_rx,
            )


LOG_PREFERENCE = ("log", "asc", "blf")
"""The CAN log read for a lane, the first of these its folder has (candump keeps the times
as written; Vector ASCII from the first frame, both to the microsecond)."""


def _can_logs(folder: RunFolder, lanes: tuple[str, ...]) -> dict[str, Path]:
    """Each lane's CAN log to export, for the lanes that have one."""
    logs: dict[str, Path] = {}
    for lane in lanes:
        for fmt in LOG_PREFERENCE:
            path = folder.can_log_path(lane, fmt)
            if path.is_file():
                logs[lane] = path
                break
    return logs


def _origin_us(logs: dict[str, Path]) -> int:
    """The first frame's time over every log (0 when there is none): the bench sends the
    first AHRS frames in the first cycle, on its own clock."""
    firsts = [next(_can_frames(path), None) for path in logs.values()]
    times = [first[0] for first in firsts if first is not None]
    return min(times) if times else 0


def _quiet(_what: str) -> None:
    """A ``progress`` that says nothing."""


def export_mcap(
    run_dir: Path,
    *,
    overwrite: bool = False,
    id_map_path: Path | None = None,
    progress: Callable[[str], None] = _quiet,
) -> ExportResult:
    """Write ``run_dir/run.mcap`` from the folder's files, telling ``progress`` which file
    it reads; :class:`RecordingError` (or a :class:`RunFolderError`) naming the file when
    one is missing or unreadable, or when ``run.mcap`` exists and ``overwrite`` is false."""
    folder = RunFolder.open(run_dir)
    target = folder.path / MCAP_FILE
    if target.exists() and not overwrite:
        raise RunFolderError(folder.path, f"{MCAP_FILE} exists already (--overwrite replaces it)")
    if not folder.signals_path.is_file():
        raise RunFolderError(folder.path, "has no signals.csv to export")
    progress(f"reading {folder.signals_path.name}")
    table = read_signals(folder.signals_path)
    lanes = _lanes_of(table.columns)
    layout = McapLayout(lanes, table.columns)
    events = read_events(folder.events_path).events if folder.events_path.is_file() else []
    transients: list[dict[str, object]] = []
    if folder.summary_path.is_file():
        transients = list(read_summary(folder.summary_path).get("transients", []))
    logs = _can_logs(folder, lanes)
    decoder = CanDecoder(
        load_id_map(id_map_path or configs_dir() / "can" / ID_MAP_FILE_NAME), lanes
    )
    partial = target.with_name(f".{MCAP_FILE}.partial")
    file = McapFile(partial, layout.channels(live=False), {"source": "export"})
    frames: dict[str, int] = {}
    try:
        for row in table.data:
            for message in layout.row_messages(row):
                file.write(message)
        for record in events:
            file.write(event_message(record))
        for record in transients:
            file.write(transient_message(record))
        clock = FrameClock(_origin_us(logs))
        for lane, path in logs.items():
            progress(f"reading {path.name}")
            count = 0
            for stamp_us, arbitration_id, dlc, data, rx in _can_frames(path):
                when_us = clock.log_time_us(lane, stamp_us)
                file.write(decoder.message(lane, when_us, arbitration_id, dlc, data, rx))
                count += 1
            frames[lane] = count
        file.close()
    except (OSError, ValueError) as error:
        file.close()
        partial.unlink(missing_ok=True)
        raise RecordingError(f"{folder.path}: cannot export: {error}") from error
    except BaseException:
        file.close()
        partial.unlink(missing_ok=True)
        raise
    os.replace(partial, target)
    return ExportResult(target, table.rows, len(events), len(transients), frames)
