"""The run loop's wait for a CPU held by other tasks (``summary.timing.run_queue``): read
from the kernel's own accounting, it shows a competing process on the loop's CPU."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from bench.paths import configs_dir
from bench.runner.run_queue import RunQueueReading

pytestmark = pytest.mark.skipif(
    RunQueueReading.now() is None or not hasattr(os, "sched_setaffinity"),
    reason="needs Linux's per-thread schedstat and CPU affinity",
)


def test_a_process_on_the_loops_cpu_shows_as_run_queue_wait(tmp_path: Path) -> None:
    """A 2 s real-time run (low rates) at a lower priority (nice 5) than a busy process on
    the same CPU: the kernel gives the CPU to the busy one most of the time, the loop waits
    for it, and the summary says how long and how often."""
    text = (configs_dir() / "scenarios" / "triplex_pitch_sas.toml").read_text()
    for old, new in (
        ("plant_hz = 1000", "plant_hz = 200"),
        ("ahrs_hz = 200", "ahrs_hz = 100"),
        ("fcc_hz = 200", "fcc_hz = 100"),
        ("compare_without_sas = true", ""),
    ):
        text = text.replace(old, new)
    scenario = tmp_path / "slow.toml"
    scenario.write_text(text)
    cpu = {min(os.sched_getaffinity(0))}

    def on_that_cpu() -> None:
        os.sched_setaffinity(0, cpu)

    def on_that_cpu_niced() -> None:
        os.sched_setaffinity(0, cpu)
        os.nice(5)

    burner = subprocess.Popen([sys.executable, "-c", "while True: pass"], preexec_fn=on_that_cpu)
    try:
        run = subprocess.run(
            [
                *(sys.executable, "-m", "bench.cli", "run", str(scenario)),
                *("--duration", "2", "--force", "--on-overload", "continue", "--no-warm-up"),
                *("--no-report", "--no-zenoh", "--no-mavlink", "--no-mcap", "--json"),
                *("--out", str(tmp_path / "run")),
            ],
            capture_output=True,
            text=True,
            timeout=300,
            check=False,
            preexec_fn=on_that_cpu_niced,
        )
    finally:
        burner.kill()
        burner.wait()
    assert run.returncode in (0, 1), run.stderr[-2000:]
    summary = json.loads(run.stdout)
    queue = summary["timing"]["run_queue"]
    # seen here: 0.48-0.53 s of wait; 54-94 preemptions with the cycles of 2026-12-18 08:00,
    # 8 with those of 11:20, cheaper: a loop that sleeps between short cycles mostly waits at
    # its wake-ups (the wait) and is seldom cut off while it runs (the preemptions)
    assert queue["involuntary_switches"] >= 1
    assert queue["wait_s"] >= 0.2  # of the run's 2 s at least


def test_the_reading_counts_from_its_start() -> None:
    start = RunQueueReading.now()
    assert start is not None
    later = RunQueueReading(start.wait_ns + 2_000_000, start.involuntary_switches + 3)
    assert later.since(start) == {"wait_s": 0.002, "involuntary_switches": 3}
