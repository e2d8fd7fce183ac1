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

``helper_run_gone`` feeds a run's helper process as a run killed outright would leave it.
"""

from __future__ import annotations

import os
import shutil
import signal
import tempfile
from collections.abc import Callable

import pytest

from bench.runner.child_pipe import start_helper

HelperRun = Callable[[str, bytes], tuple[int, str]]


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


@pytest.fixture
def helper_run_gone() -> HelperRun:
    """``run(module, stdin)``: start helper ``module`` (``child_pipe.start_helper``), close
    the end of its stdout the run would read its answer from (as when the run was killed
    before reading it), hand it ``stdin`` and end of file; its exit code and stderr."""

    def run(module: str, stdin: bytes) -> tuple[int, str]:
        process = start_helper(module)
        assert process.stdin is not None and process.stdout is not None
        assert process.stderr is not None
        process.stdout.close()
        process.stdin.write(stdin)
        process.stdin.close()
        try:
            code = process.wait(timeout=120.0)
        finally:
            if process.poll() is None:
                process.kill()
                process.wait()
        said = process.stderr.read().decode(errors="replace")
        process.stderr.close()
        return code, said

    return run
