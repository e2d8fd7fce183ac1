"""Ctrl-C and SIGTERM during a run: noted when they come, acted on between two cycles.

Python raises ``KeyboardInterrupt`` wherever the main thread happens to be, which can be
halfway through handing frames to the CAN log writer or between writing a row and forgetting
it: a frame lost, a chunk or a row written twice. :func:`stop_on_signals` installs handlers
that only note the signal; the run loop calls :meth:`StopRequest.check` at the start of each
cycle, which raises ``KeyboardInterrupt`` (SIGINT) or :class:`TerminatedError` (SIGTERM)
there, where nothing is half done. The wait for a cycle's deadline is at most a period, so a
real-time run stops within a millisecond. A second signal while the first is pending raises
at once: a run stuck while closing can still be stopped.
"""

from __future__ import annotations

import contextlib
import signal
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType
from typing import Any

_SIGNALS: tuple[int, ...] = (signal.SIGINT, signal.SIGTERM)


class TerminatedError(Exception):
    """SIGTERM, turned into an exception so the ``finally`` blocks run."""


def _exception(signum: int) -> BaseException:
    return KeyboardInterrupt() if signum == signal.SIGINT else TerminatedError()


class StopRequest:
    """The first stop signal of a run, if one came (see the module docstring)."""

    def __init__(self) -> None:
        self.signum: int | None = None

    def note(self, signum: int, _frame: FrameType | None) -> None:
        """The signal handler: note the first signal, raise on the next."""
        if self.signum is not None:
            raise _exception(signum)
        self.signum = signum

    def check(self) -> None:
        """Raise the exception of the noted signal, if any."""
        if self.signum is not None:
            raise _exception(self.signum)


@contextmanager
def stop_on_signals() -> Iterator[StopRequest]:
    """Route SIGINT and SIGTERM to a :class:`StopRequest` for the duration of the block.

    Signals that are ignored (a shell's background job ignores SIGINT) stay ignored, and off
    the main thread, where Python does not allow handlers, nothing is changed.
    """
    request = StopRequest()
    previous: dict[int, Any] = {}
    with contextlib.suppress(ValueError):  # not the main thread
        for signum in _SIGNALS:
            if signal.getsignal(signum) is not signal.SIG_IGN:
                previous[signum] = signal.signal(signum, request.note)
    try:
        yield request
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
