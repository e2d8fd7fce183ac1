"""The run's side of its recording process (``bench.recording.mcap_writer``).

The run loop only keeps what it hands over: a row of ``signals.csv`` (the list it has just
written), an event, a transient, a monitor tick's payload, and the CAN log writer's own
pickled chunks of frames (:meth:`RecordingProcess.can_chunk`, so the frames are packed and
pickled once for both). In a cycle's slack :meth:`RecordingProcess.write` pickles the kept
items and writes what the pipe takes without waiting; the recording process builds the
JSON messages, writes ``run.mcap`` and publishes to Foxglove on the other core.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import select
import time
from collections.abc import Callable, Mapping
from typing import IO, Any

from bench.recording.errors import RecordingError
from bench.recording.mcap_setup import WriterSetup
from bench.recording.signals import FloatRow
from bench.runner.child_pipe import (
    HelperStoppedError,
    encode_chunk,
    start_helper,
    stop_helper,
    wait_for_helper,
    write_to_helper,
)

PIPE_BYTES = 1 << 20
ITEMS_PER_CHUNK = 16
"""Items are pickled and handed over this many at a time (and the rest at the end)."""
SEND_AT_BYTES = 32 << 10
SEND_EVERY_S = 0.1
"""The pickled bytes go to the pipe once this many have gathered, or this long after the
last write: one write per cycle (a wake-up of the recording process each time) had cost the
run about as much as the rows themselves; the live view lags by at most about this."""
BLOCK_AT_BYTES = 8 << 20
"""If the recording process falls this far behind, the run waits for it."""
READY_TIMEOUT_S = 60.0
CLOSE_TIMEOUT_S = 300.0


class RecordingProcess:
    """Starts the recording process and hands it the run's data, off the cycle's work.

    :meth:`wait_ready` raises :class:`RecordingError` if the process could not open the
    file or bind the server (and returns the server's port). :meth:`close` hands over
    everything kept, ends the pipe and waits until the file is complete and fsynced.
    Should the run die without closing, the process still completes the file with what it
    was handed.
    """

    def __init__(self, setup: WriterSetup) -> None:
        self.setup = setup
        self._items: list[tuple[Any, ...]] = []
        self._out = bytearray()
        self._closed = False
        self._failed: RecordingError | None = None
        self.port = 0
        self._ready = False
        self._sent_s = 0.0
        # in its own session (a Ctrl-C for the run is not one for its recording), at idle
        # priority from the start, every thread of it (the live server's too)
        self._process = start_helper("bench.recording.mcap_writer")
        assert self._process.stdin is not None
        self._stdin: IO[bytes] = self._process.stdin
        self._fd = self._stdin.fileno()
        with contextlib.suppress(OSError):
            fcntl.fcntl(self._fd, fcntl.F_SETPIPE_SZ, PIPE_BYTES)
        os.set_blocking(self._fd, False)
        self._out += encode_chunk(setup.to_dict())
        self._send(block=True)

    @property
    def pid(self) -> int:
        """The recording process's id."""
        return self._process.pid

    @property
    def live_url(self) -> str | None:
        """``ws://HOST:PORT`` of the live Foxglove server once ready (``None`` without one)."""
        live = self.setup.foxglove
        return None if live is None or not self.port else f"ws://{live[0]}:{self.port}"

    @property
    def backlog(self) -> int:
        """Items kept, not yet handed over."""
        return len(self._items)

    def wait_ready(self) -> int:
        """Return the live server's port (0 without one) once the process is ready;
        :class:`RecordingError` if it could not start. The run waits only when it serves
        the live view (to say where); else :meth:`close` does."""
        if self._ready:
            return self.port
        stdout = self._process.stdout
        assert stdout is not None
        readable, _, _ = select.select([stdout], [], [], READY_TIMEOUT_S)
        line = stdout.readline().decode(errors="replace").strip() if readable else ""
        if not line.startswith("ok "):
            raise self._failure(f"could not start ({line or 'no answer'})")
        self.port = int(line.split()[1])
        self._ready = True
        return self.port

    def origin(self, t_s: float) -> None:
        """The bench clock's time of the run's first cycle (CAN times are taken from it)."""
        self._items.append(("origin", t_s))

    def row(self, values: FloatRow) -> None:
        """Keep one row of ``signals.csv``, as written."""
        self._items.append(("row", values))

    def event(self, record: Mapping[str, Any]) -> None:
        """Keep one event record, as written to ``events.jsonl``."""
        self._items.append(("event", record))

    def transient(self, record: Mapping[str, Any]) -> None:
        """Keep one transient record."""
        self._items.append(("transient", record))

    def tick(self, topic: str, t_s: float, payload: Mapping[str, Any]) -> None:
        """Keep one monitor-tick message (``/timing``, ``/lanes``, ...)."""
        self._items.append(("tick", topic, t_s, payload))

    def can_chunk(self, chunk: bytes) -> None:
        """One chunk of CAN records, already pickled by the CAN log process."""
        self._hand_over_items()  # what came before the frames goes first
        self._out += chunk

    def write(self, keep_going: Callable[[], bool] | None = None, force: bool = False) -> None:
        """Pickle the kept items (when there are enough of them, or ``force``) and,
        when enough bytes have gathered or time has passed (``SEND_AT_BYTES``,
        ``SEND_EVERY_S``), write what the pipe takes without waiting; only if
        ``keep_going()``."""
        if keep_going is not None and not keep_going():
            return
        if len(self._items) >= ITEMS_PER_CHUNK or force:
            self._hand_over_items()
        size = len(self._out)
        if size >= SEND_AT_BYTES or (size and time.monotonic() - self._sent_s >= SEND_EVERY_S):
            self._send(block=size >= BLOCK_AT_BYTES)

    def close(self) -> None:
        """Hand everything over, end the pipe, wait for the file to be complete; closing
        twice is harmless. :class:`RecordingError` if the process failed."""
        if self._closed:
            return
        self._closed = True
        if self._failed is not None:
            return  # raised once already, where it happened
        try:
            self.wait_ready()
            self._hand_over_items()
            self._send(block=True)
        finally:
            self._stdin.close()
        problem = wait_for_helper(self._process, CLOSE_TIMEOUT_S)
        if problem is not None:
            raise self._failure(problem)

    def _hand_over_items(self) -> None:
        if self._items:
            self._out += encode_chunk(("items", self._items))
            self._items = []

    def _send(self, block: bool) -> None:
        if self._failed is not None:
            raise self._failed
        try:
            write_to_helper(self._fd, self._out, self._process, block=block)
        except HelperStoppedError:
            raise self._failure("stopped while data was waiting") from None
        if not self._out:
            self._sent_s = time.monotonic()

    def _failure(self, what: str) -> RecordingError:
        detail = stop_helper(self._process)
        where = self.setup.mcap_path or "the live Foxglove server"
        self._failed = RecordingError(
            f"recording process {what}{': ' + detail if detail else ''} ({where})"
        )
        return self._failed
