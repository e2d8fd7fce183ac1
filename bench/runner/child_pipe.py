"""What the run's helper processes (the CAN log writer, the no-SAS shadow) share: chunks of
pickle on a pipe, and the idle priority that keeps them off the run's core."""

from __future__ import annotations

import contextlib
import os
import pickle
import select
import struct
import subprocess
import sys
from collections.abc import Callable
from typing import IO, Any, TypeVar

Job = TypeVar("Job")

LENGTH = struct.Struct("<I")
"""Each chunk on the pipe is its length, then that many bytes of pickle."""


def encode_chunk(value: object) -> bytes:
    """``value`` pickled and length-prefixed, ready for the pipe."""
    payload = pickle.dumps(value, pickle.HIGHEST_PROTOCOL)
    return LENGTH.pack(len(payload)) + payload


def read_chunk(stream: IO[bytes]) -> Any | None:
    """The next chunk's value, or ``None`` at a clean end of file (``EOFError`` if cut)."""
    head = stream.read(LENGTH.size)
    if not head:
        return None
    if len(head) != LENGTH.size:
        raise EOFError("the pipe ended inside a chunk's length")
    (size,) = LENGTH.unpack(head)
    payload = stream.read(size)
    if len(payload) != size:
        raise EOFError(f"the pipe ended {size - len(payload)} bytes short of a chunk")
    return pickle.loads(payload)


def start_helper(module: str) -> subprocess.Popen[bytes]:
    """``python -m module`` with pipes on stdin, stdout and stderr, in its own session (a
    Ctrl-C for the run is the run's to handle), run only on CPU time nobody else wants.

    The parent lowers it to ``SCHED_IDLE`` at once, before the new interpreter has imported
    anything: a helper process must never take the core from the run's 1 ms loop (the CAN
    log writer at normal priority did, and the loop's overruns doubled), and its start-up, a
    fresh interpreter importing its libraries, would otherwise compete with the run's warm-up
    and first cycles. Where the policy is missing, the process runs as it is.
    """
    process = subprocess.Popen(
        [sys.executable, "-m", module],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        start_new_session=True,
    )
    with contextlib.suppress(AttributeError, OSError):
        os.sched_setscheduler(process.pid, os.SCHED_IDLE, os.sched_param(0))
    return process


def answer(stdout: IO[bytes], line: str) -> bool:
    """Say ``line`` to the run on a helper's ``stdout``; ``False`` if nobody reads it any more.

    The run does not wait for its helpers' answers before its cycles, so a run killed
    outright early may be gone before a helper, at idle priority, has answered: the write
    fails with ``EPIPE``. The helper is to carry on with what it was handed (the recording
    process used to die of it with ``run.mcap`` never completed), so its ``stdout`` is then
    pointed at ``/dev/null``: nothing written later fails, not even the interpreter's last
    flush of the line at exit.
    """
    try:
        stdout.write(f"{line}\n".encode())
        stdout.flush()
    except BrokenPipeError:
        devnull = os.open(os.devnull, os.O_WRONLY)
        try:
            os.dup2(devnull, stdout.fileno())
        finally:
            os.close(devnull)
        return False
    return True


class HelperStoppedError(Exception):
    """The helper process ended while bytes were still waiting for its pipe."""


def write_to_helper(
    fd: int, out: bytearray, process: subprocess.Popen[bytes], *, block: bool
) -> None:
    """Write what the non-blocking pipe ``fd`` takes of ``out``, deleting it from ``out``; all
    of it when ``block`` (waiting on the pipe a second at a time). :class:`HelperStoppedError` when
    ``process`` is gone meanwhile."""
    while out:
        try:
            written = os.write(fd, out)
        except BlockingIOError:
            if not block:
                return
            select.select([], [fd], [], 1.0)
            if process.poll() is not None:
                raise HelperStoppedError from None
            continue
        except BrokenPipeError:
            raise HelperStoppedError from None
        del out[:written]


def serve_job(job_type: type[Job], fly: Callable[[Job, IO[bytes]], None], what: str) -> int:
    """A helper process's ``main``: read one ``job_type`` chunk on stdin, ``fly`` it onto
    stdout; 0 when done (or when the run stopped reading first), 1 with one line on stderr,
    starting with ``what``, on any error (the run reads that line)."""
    try:
        job = read_chunk(sys.stdin.buffer)
        if not isinstance(job, job_type):
            raise TypeError(f"expected a {job_type.__name__} on stdin, got {type(job).__name__}")
        fly(job, sys.stdout.buffer)
    except BrokenPipeError:
        return 0  # the run ended first (interrupted): nobody wants the rest
    except Exception as error:
        print(f"{what}: {type(error).__name__}: {error}", file=sys.stderr)
        return 1
    return 0


def stop_helper(process: subprocess.Popen[bytes]) -> str:
    """Kill ``process`` if it still runs, wait for it, close its outputs; what it said on
    stderr (its last words, for the error that names it)."""
    if process.poll() is None:
        process.kill()
    process.wait()
    return close_helper_pipes(process)


def wait_for_helper(process: subprocess.Popen[bytes], timeout_s: float) -> str | None:
    """Wait up to ``timeout_s`` for a helper whose input has ended: what went wrong (it was
    killed for taking longer, or it exited with an error), or ``None`` with its outputs
    closed."""
    try:
        code = process.wait(timeout_s)
    except subprocess.TimeoutExpired:
        process.kill()
        return f"did not finish within {timeout_s:g} s"
    if code != 0:
        return f"exited with code {code}"
    close_helper_pipes(process)
    return None


def close_helper_pipes(process: subprocess.Popen[bytes]) -> str:
    """Close an ended helper's outputs; what it said on stderr."""
    said = b""
    stderr, stdout = process.stderr, process.stdout
    if stderr is not None and not stderr.closed:
        said = stderr.read()
        stderr.close()
    if stdout is not None and not stdout.closed:
        stdout.close()
    return said.decode(errors="replace").strip()
