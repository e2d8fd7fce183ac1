"""Suite-wide setup: the subprocess tests' Ctrl-C must reach their children.

Several tests send SIGINT to a child process (python-can's logger, a recording process, a
run) and expect it to stop as after Ctrl-C. A shell that starts pytest as a background job
makes it ignore SIGINT, every child inherits that, and Python then never turns SIGINT into
KeyboardInterrupt. With a handler installed here instead, each child starts with SIGINT at
its default again (exec resets handled signals), as from a terminal.
"""

from __future__ import annotations

import signal


def pytest_configure() -> None:
    """Undo an inherited "ignore SIGINT" before any test starts a child."""
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)
