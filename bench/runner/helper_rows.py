"""Rows a helper process computes ahead of the run and hands over in chunks on its stdout.

The no-SAS shadow and the no-fault reference of a real-time run each fly a model of their own
in a child process (``child_pipe.start_helper``: idle priority, the other core) and write
chunks of rows (``child_pipe.encode_chunk``: lists of tuples). :class:`HelperRows` starts
such a process on a job, takes what its pipe holds without blocking the run (or waiting a
bounded time when asked to) and keeps the rows in order. A process that fails or ends early
leaves :attr:`HelperRows.failure` saying why, with its stderr line.
"""

from __future__ import annotations

import os
import pickle
import select
from collections import deque
from typing import Any

from bench.runner.child_pipe import LENGTH, encode_chunk, start_helper, stop_helper

READ_BYTES = 1 << 16


class HelperRows:
    """``python -m module`` flying ``job`` (pickled on its stdin), and its rows as they come.

    ``what`` names the helper in :attr:`failure` (``"no-SAS shadow process"``). The owner
    reads only while it needs more rows, so a read after the end of file is a failure.
    """

    def __init__(self, module: str, job: object, what: str) -> None:
        self._process = start_helper(module)
        assert self._process.stdin is not None and self._process.stdout is not None
        self._process.stdin.write(encode_chunk(job))
        self._process.stdin.close()
        self._fd = self._process.stdout.fileno()
        os.set_blocking(self._fd, False)
        self._buffer = bytearray()
        self._what = what
        self.rows: deque[tuple[Any, ...]] = deque()
        """Rows received and not yet taken by the owner (it pops them)."""
        self.received = 0
        """Rows received so far in all."""
        self.ended = False
        self.failure: str | None = None

    @property
    def pid(self) -> int:
        """The helper process's id."""
        return self._process.pid

    def read(self, timeout_s: float) -> bool:
        """Take what the pipe holds, waiting up to ``timeout_s`` for it; True if rows came."""
        if self.ended:
            self._fail("ended before the run's last row")
            return False
        readable, _, _ = select.select([self._fd], [], [], timeout_s)
        if not readable:
            if self._process.poll() is not None and self._process.returncode != 0:
                self._fail(f"exited with code {self._process.returncode}")
            return False
        try:
            data = os.read(self._fd, READ_BYTES)
        except BlockingIOError:
            return False
        if not data:
            self.ended = True
            return False
        self._buffer += data
        return self._parse()

    def _parse(self) -> bool:
        got = False
        buffer = self._buffer
        while len(buffer) >= LENGTH.size:
            (size,) = LENGTH.unpack_from(buffer)
            if len(buffer) < LENGTH.size + size:
                break
            chunk = pickle.loads(bytes(buffer[LENGTH.size : LENGTH.size + size]))
            del buffer[: LENGTH.size + size]
            self.rows.extend(chunk)
            self.received += len(chunk)
            got = True
        return got

    def _fail(self, what: str) -> None:
        if self.failure is None:
            detail = stop_helper(self._process)
            self.failure = f"{self._what} {what}" + (f": {detail}" if detail else "")

    def close(self) -> None:
        """Stop the process (it may still be flying rows nobody wants); twice is harmless."""
        stop_helper(self._process)
