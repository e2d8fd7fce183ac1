"""The run's CAN logs: python-can writers in a child process, fed the frames after the fact.

The rig hands the frames it sends or receives to :meth:`CanLogProcess.sink`, a batch at a
time (a sample's ten AHRS frames, a lane's commands), which only keeps them; when a cycle has
time to spare, the run loop has :meth:`CanLogProcess.write` pack
the kept frames (``bench.runner.frame_records``) and hand them to the writer process
(``bench.runner.can_log_writer``) over a pipe. Packing takes a fraction of a microsecond a
frame where formatting a line takes about ten, and the writer works on the other core. The
files are the same as if each frame had been written at once by the same writers.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import select
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import IO

import can

from bench.recording.errors import RecordingError
from bench.runner.child_pipe import (
    HelperStoppedError,
    encode_chunk,
    start_helper,
    stop_helper,
    wait_for_helper,
    write_to_helper,
)
from bench.runner.frame_records import FramePacker

PIPE_BYTES = 1 << 20
"""The pipe's buffer is raised to this where the kernel allows (seconds of frames)."""
CHUNK_FRAMES = 128
"""Frames are handed to the pipe this many at a time (and the rest at the end): packed, 128
frames are a few short byte strings, pickled and written in about 10 us, a small piece of a
1 ms cycle's slack (when each frame was pickled as a tuple, 256 at a time made cycles
overrun); fewer, larger hand-overs spend fewer system calls per frame."""
BLOCK_AT_BYTES = 8 << 20
"""If the writer falls this far behind, the run waits for it rather than hold more."""
READY_TIMEOUT_S = 60.0
CLOSE_TIMEOUT_S = 120.0


class CanLogProcess:
    """Holds the frames of each lane bus and hands them to the log writer process.

    ``paths`` gives each lane bus its files (the suffix picks the format). The writer starts
    at once, and the run need not wait for it: frames are held (then queued on the pipe)
    until it reads them. Its answer is looked for at each hand-over without waiting, and
    waited for by :meth:`wait_ready` and :meth:`close`; a writer that could not open its
    files is a :class:`RecordingError` naming them. :meth:`close` hands over every frame
    still held, ends the pipe and waits until the writer has closed and fsynced the files.
    Should the run die without closing, the writer still writes everything it was handed.
    """

    def __init__(
        self, paths: Mapping[str, Sequence[Path]], tee: Callable[[bytes], None] | None = None
    ) -> None:
        self._tee = tee
        """Also gets every pickled chunk of frames (the MCAP recording process's feed)."""
        self._paths = {lane: tuple(lane_paths) for lane, lane_paths in paths.items()}
        self._lane_index = {lane: index for index, lane in enumerate(self._paths)}
        self._pending: deque[tuple[int, Sequence[can.Message]]] = deque()
        self._backlog = 0
        self._packer = FramePacker()
        self._out = bytearray()
        self._closed = False
        self._ready = False
        self._failed: RecordingError | None = None
        # in its own session: a Ctrl-C for the run is not one for its logs
        self._process = start_helper("bench.runner.can_log_writer")
        assert self._process.stdin is not None
        self._stdin: IO[bytes] = self._process.stdin
        self._fd = self._stdin.fileno()
        with contextlib.suppress(OSError):  # above the kernel's limit: the default size
            fcntl.fcntl(self._fd, fcntl.F_SETPIPE_SZ, PIPE_BYTES)
        os.set_blocking(self._fd, False)
        self._out += encode_chunk([[str(path) for path in p] for p in self._paths.values()])
        self._send(block=True)

    @property
    def writer_pid(self) -> int:
        """The writer process's id."""
        return self._process.pid

    @property
    def backlog(self) -> int:
        """Frames held, not yet handed to the writer."""
        return self._backlog

    def sink(self, lane: str, frames: Sequence[can.Message]) -> None:
        """Hold frames sent or received on ``lane``'s bus, in order, for its logs."""
        self._pending.append((self._lane_index[lane], frames))
        self._backlog += len(frames)

    def wait_ready(self) -> None:
        """Return once the writer has opened every file; :class:`RecordingError` if not."""
        if not self._answered(READY_TIMEOUT_S):
            raise self._failure("could not open the CAN logs (no answer)")

    def _answered(self, timeout_s: float) -> bool:
        """Whether the writer has said it opened every file, waiting up to ``timeout_s`` for
        its answer; :class:`RecordingError` if it said it could not."""
        if self._ready:
            return True
        stdout = self._process.stdout
        assert stdout is not None
        readable, _, _ = select.select([stdout], [], [], timeout_s)
        if not readable:
            return False
        line = stdout.readline()
        if line != b"ok\n":
            reason = line.decode(errors="replace").strip() or "no answer"
            raise self._failure(f"could not open the CAN logs ({reason})")
        self._ready = True
        return True

    def write(self, keep_going: Callable[[], bool] | None = None, limit: int | None = None) -> int:
        """Hand held frames over in order while ``keep_going()`` (checked before each batch)
        and until at least ``limit`` of them are taken; returns how many were taken."""
        pending, packer = self._pending, self._packer
        if not pending:
            return 0
        done = 0
        while pending and (limit is None or done < limit) and (keep_going is None or keep_going()):
            lane, frames = pending.popleft()
            packer.add(lane, frames)
            done += len(frames)
            if packer.frames >= CHUNK_FRAMES:
                self._hand_over(block=False)
        self._backlog -= done
        return done

    def flush(self) -> None:
        """Hand every held frame to the writer, waiting for the pipe if need be."""
        self.write()
        self._hand_over(block=True)

    def close(self) -> None:
        """Flush, end the pipe, wait for the writer to close its files; closing twice is
        harmless. :class:`RecordingError` if the writer failed."""
        if self._closed:
            return
        self._closed = True
        if self._failed is not None:
            return  # raised once already, where it happened
        try:
            self.wait_ready()
            self.flush()
        finally:
            self._stdin.close()
        problem = wait_for_helper(self._process, CLOSE_TIMEOUT_S)
        if problem is not None:
            raise self._failure(problem)

    def _hand_over(self, block: bool) -> None:
        """Pickle the packed frames onto the outgoing bytes and write what the pipe takes
        (all of it when ``block``, or when the writer is far behind)."""
        if self._packer.frames:
            chunk = encode_chunk(self._packer.take())
            self._out += chunk
            if self._tee is not None:
                self._tee(chunk)
        self._send(block=block or len(self._out) >= BLOCK_AT_BYTES)

    def _send(self, block: bool) -> None:
        if self._failed is not None:
            raise self._failed
        self._answered(0.0)
        try:
            write_to_helper(self._fd, self._out, self._process, block=block)
        except HelperStoppedError:
            raise self._failure("stopped while frames were waiting") from None

    def _failure(self, what: str) -> RecordingError:
        """The error to raise (and remember), with the writer's own last words."""
        detail = stop_helper(self._process)
        files = ", ".join(str(path) for paths in self._paths.values() for path in paths)
        self._failed = RecordingError(
            f"CAN log writer {what}{': ' + detail if detail else ''} ({files})"
        )
        return self._failed
