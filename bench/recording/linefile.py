"""An append-only file of whole text lines that survives an interruption at any point.

Both ``signals.csv`` and ``events.jsonl`` are written through :class:`LineFile`: data goes
straight to the OS in whole-line chunks (one ``write`` per chunk, no hidden buffer that could
split a line at a byte boundary), and :meth:`LineFile.close` cuts off any partial last line
that an exception raised inside a ``write`` could have left, then fsyncs. A reader therefore
only ever sees complete lines.
"""

from __future__ import annotations

import io
import os
from pathlib import Path

from bench.recording.errors import RecorderClosedError


class LineFile:
    """A raw, unbuffered file opened for writing whole lines; closing twice is harmless.

    ``durable=False`` skips the fsync at close (0.5-2 ms a file here): for files thrown away
    at once, such as the warm-up's rows.
    """

    def __init__(self, path: Path, *, durable: bool = True) -> None:
        self.path = path
        self.durable = durable
        self._file: io.FileIO | None = io.FileIO(path, "w+")

    @property
    def closed(self) -> bool:
        """True once :meth:`close` has run."""
        return self._file is None

    def write(self, data: bytes) -> None:
        """Write ``data`` (whole lines, ending in a newline) to the OS, retrying short writes."""
        if self._file is None:
            raise RecorderClosedError(f"{self.path} is closed")
        view = memoryview(data)
        while view:
            written = self._file.write(view)
            view = view[written or 0 :]

    def close(self) -> None:
        """Drop a partial last line if an interrupted write left one, fsync (when durable)
        and close."""
        file = self._file
        if file is None:
            return
        self._file = None
        try:
            _truncate_partial_line(file)
            if self.durable:
                os.fsync(file.fileno())
        finally:
            file.close()


def _truncate_partial_line(file: io.FileIO) -> None:
    """Cut the file back to just after its last newline (no-op when it already ends in one)."""
    size = file.seek(0, os.SEEK_END)
    end = size
    block = 4096
    while end > 0:
        start = max(0, end - block)
        file.seek(start)
        chunk = file.read(end - start) or b""
        newline = chunk.rfind(b"\n")
        if newline >= 0:
            keep = start + newline + 1
            break
        end = start
    else:
        keep = 0
    if keep != size:
        file.truncate(keep)
    file.seek(keep)
