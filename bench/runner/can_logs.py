"""The run's CAN logs: one python-can writer per lane bus and format, fed after the fact.

The rig hands every frame it sends or receives to :meth:`DeferredCanLogs.sink`, which only
keeps it; the run loop writes the kept frames when a cycle has time to spare. The files are
the same as if each frame had been written at once, and the cycles do not pay for them.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from contextlib import ExitStack

import can

from bench.recording import RunFolder
from links.can.logs import log_writer


def open_lane_logs(
    stack: ExitStack, folder: RunFolder, lanes: tuple[str, ...], formats: tuple[str, ...]
) -> dict[str, list[can.Listener]]:
    """One python-can log writer per lane bus and format (candump ``.log``, ``.asc``, ...),
    each stopped (flushed and closed) when ``stack`` closes."""
    logs: dict[str, list[can.Listener]] = {}
    for lane in lanes:
        logs[lane] = []
        for fmt in formats:
            writer = log_writer(folder.can_log_path(lane, fmt))
            stack.callback(writer.stop)
            logs[lane].append(writer)
    return logs


class DeferredCanLogs:
    """Holds the frames of each lane bus until :meth:`write` gives them to its writers."""

    def __init__(self, writers: dict[str, list[can.Listener]]) -> None:
        self._writes = {
            lane: tuple(writer.on_message_received for writer in lane_writers)
            for lane, lane_writers in writers.items()
        }
        self._pending: deque[tuple[str, can.Message]] = deque()

    @property
    def backlog(self) -> int:
        """Frames waiting to be written."""
        return len(self._pending)

    def sink(self, lane: str, frame: can.Message) -> None:
        """Hold one frame sent or received on ``lane``'s bus for its logs."""
        self._pending.append((lane, frame))

    def flush(self) -> None:
        """Write every held frame, in order."""
        self.write()

    def write(self, keep_going: Callable[[], bool] | None = None, limit: int | None = None) -> int:
        """Write held frames in order while ``keep_going()`` (checked before each) and at most
        ``limit`` of them; returns how many were written."""
        writes = self._writes
        pending = self._pending
        done = 0
        while pending and done != limit and (keep_going is None or keep_going()):
            lane, frame = pending.popleft()
            for write in writes[lane]:
                write(frame)
            done += 1
        return done
