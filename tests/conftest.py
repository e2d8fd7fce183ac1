"""Suite-wide setup: the subprocess tests' Ctrl-C must reach their children, and no test
touches the user's model cache.

Several tests send SIGINT to a child process (python-can's logger, a recording process, a
run) and expect it to stop as after Ctrl-C. A shell that starts pytest as a background job
makes it ignore SIGINT, every child inherits that, and Python then never turns SIGINT into
KeyboardInterrupt. With a handler installed here instead, each child starts with SIGINT at
its default again (exec resets handled signals), as from a terminal.

Plants and filters keep their discretised matrices in a disk cache (``plant.model_cache``);
the suite, and every process it starts, uses a throwaway one instead of
``~/.cache/hilbench`` (the cache's own tests point it at their ``tmp_path``).
"""

from __future__ import annotations

import os
import shutil
import signal
import tempfile

import pytest


def pytest_configure(config: pytest.Config) -> None:
    """Undo an inherited "ignore SIGINT" before any test starts a child; point the model
    cache at a directory of this session (before collection, which may build models)."""
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    before = os.environ.get("HILBENCH_CACHE_DIR")
    cache = tempfile.mkdtemp(prefix="hilbench-test-cache-")
    os.environ["HILBENCH_CACHE_DIR"] = cache

    def restore() -> None:
        shutil.rmtree(cache, ignore_errors=True)
        if before is None:
            os.environ.pop("HILBENCH_CACHE_DIR", None)
        else:
            os.environ["HILBENCH_CACHE_DIR"] = before

    config.add_cleanup(restore)
