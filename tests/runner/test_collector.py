"""The garbage collector during ``hilbench run``: off for the start-up, on over only what
each loop allocates, and back as it was after."""

from __future__ import annotations

import gc
import json
import socket
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

from bench.runner.collector import collection_paused, setup_frozen

PROBE = """
import gc, json, sys
import bench.cli, bench.commands.run
seen = []
def note(phase, info):
    if phase == "start":
        seen.append(gc.get_freeze_count())
handler = bench.commands.run.run
def counted(args):  # from the run command's start to its end
    gc.callbacks.append(note)
    try:
        return handler(args)
    finally:
        gc.callbacks.remove(note)
bench.commands.run.run = counted
code = bench.cli.main(sys.argv[1:])
print(json.dumps({"code": code, "frozen_counts": seen, "enabled_after": gc.isenabled()}))
"""


def test_a_run_collects_nothing_outside_its_loops_and_leaves_the_collector_on(
    tmp_path: Path, free_port: Callable[..., int]
) -> None:
    command = [
        sys.executable,
        "-c",
        PROBE,
        "run",
        "--duration",
        "0.05",
        "--force",
        "--no-report",
        "--out",
        str(tmp_path / "run"),
        "--zenoh-endpoint",
        f"tcp/127.0.0.1:{free_port()}",
        "--mavlink-url",
        f"udpout:127.0.0.1:{free_port(socket.SOCK_DGRAM)}",
    ]
    done = subprocess.run(command, capture_output=True, text=True, timeout=240, check=True)
    probe = json.loads(done.stdout.splitlines()[-1])
    assert probe["code"] in (0, 1), done.stderr[-2000:]  # a verdict, not bad input
    # imports, scenario, rig and helpers: no collection; inside the loops everything built
    # before them is frozen, so any collection there has a non-zero freeze count
    assert all(count > 0 for count in probe["frozen_counts"]), probe["frozen_counts"]
    assert probe["enabled_after"] is True


def test_the_pause_and_the_frozen_loop_restore_the_collector_as_it_was() -> None:
    assert gc.isenabled()
    with collection_paused():
        assert not gc.isenabled()
        with setup_frozen():
            assert gc.isenabled() and gc.get_freeze_count() > 0
        assert not gc.isenabled() and gc.get_freeze_count() == 0
    assert gc.isenabled()
    with setup_frozen():  # a run called with the collector on (tests, campaign workers)
        assert gc.isenabled()
    assert gc.isenabled() and gc.get_freeze_count() == 0
