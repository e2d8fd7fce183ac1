"""The CAN log writer process: python-can writers fed, over a pipe, by the run that owns it.

``python -m bench.runner.can_log_writer`` reads length-prefixed pickled chunks on stdin:
first the log paths of each lane bus, then lists of frame records, until end of file. It
answers the paths with one line on stdout, ``ok`` once every file is open, or ``error:
<why>`` (a run already gone does not stop it: ``child_pipe.answer``). At end of file (the
run closed the pipe, or died) it writes what it holds, stops every writer (flushed, fsynced,
closed) and exits 0; any error is one line on stderr and exit 1. It runs in its own session,
so a Ctrl-C meant for the run does not cut its logs short, and at idle priority, so it never
takes a core from the run.

A chunk of frames is a list of items, packed classic data frames or ``(lane_index,
can.Message)`` for the others (``bench.runner.frame_records``).
"""

from __future__ import annotations

import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import IO

import can

from bench.runner.child_pipe import answer, read_chunk
from bench.runner.frame_records import frame_messages
from links.can.logs import log_writer


def _open_writers(paths: Sequence[Sequence[str]]) -> list[list[can.Listener]]:
    writers: list[list[can.Listener]] = []
    try:
        for lane_paths in paths:
            writers.append([])
            for path in lane_paths:
                writers[-1].append(log_writer(Path(path)))
    except BaseException:
        for lane_writers in writers:
            for writer in lane_writers:
                writer.stop()
        raise
    return writers


def _close(writers: list[list[can.Listener]], paths: Sequence[Sequence[str]]) -> None:
    """Stop every writer (a binary log writes its last block then), then fsync each file."""
    for lane_writers in writers:
        for writer in lane_writers:
            writer.stop()
    for lane_paths in paths:
        for path in lane_paths:
            descriptor = os.open(path, os.O_RDONLY)
            try:
                os.fsync(descriptor)
            finally:
                os.close(descriptor)


def serve(stdin: IO[bytes], stdout: IO[bytes]) -> None:
    """Open the logs named by the first chunk, then write every frame until end of file."""
    paths = read_chunk(stdin)
    if paths is None:
        return
    try:
        writers = _open_writers(paths)
    except (OSError, ValueError) as error:
        answer(stdout, f"error: {error}")
        raise
    try:
        answer(stdout, "ok")  # a run already gone does not stop the logs (child_pipe.answer)
        while (records := read_chunk(stdin)) is not None:
            for lane_index, message in frame_messages(records):
                for writer in writers[lane_index]:
                    writer.on_message_received(message)
    finally:
        _close(writers, paths)


def main() -> int:
    """Serve stdin until end of file; 0 when every log was written and closed."""
    try:
        serve(sys.stdin.buffer, sys.stdout.buffer)
    except Exception as error:  # the run reads this line; the logs are closed by then
        print(f"CAN log writer: {type(error).__name__}: {error}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
