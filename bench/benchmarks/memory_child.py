"""Child process of the memory benchmark: ``python -m bench.benchmarks.memory_child S [--idle]``.

Runs the default scenario in real time for ``S`` seconds (or, with ``--idle``, imports the
same modules and sleeps: the baseline) while a thread samples ``/proc/self/statm``; prints
JSON with the peak RSS (KiB) and the ``(t, rss_bytes)`` samples.

The peak is the kernel's high-water mark of this program's memory (``VmHWM``), not
``ru_maxrss``: Linux carries into that the RSS of the process the child was forked from,
before its ``exec``, so a child of a ``hilbench bench`` that had grown to 116 MiB reported
116 MiB whatever it used itself (the run 84 MiB and the idle child 61 MiB, started from a
small parent).
"""

from __future__ import annotations

import json
import os
import sys
import threading
import time
from collections.abc import Sequence

from bench.benchmarks.rig_runs import DEFAULT_SCENARIO, run_rig
from bench.scenario.model import RunMode

SAMPLE_PERIOD_S = 0.1


def _rss_bytes() -> int:
    with open("/proc/self/statm", encoding="ascii") as statm:
        return int(statm.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def _peak_rss_kib() -> int:
    """This program's peak resident set, from ``/proc/self/status`` (``VmHWM``, in kB)."""
    with open("/proc/self/status", encoding="ascii") as status:
        for line in status:
            if line.startswith("VmHWM:"):
                return int(line.split()[1])
    raise RuntimeError("no VmHWM in /proc/self/status")


def main(argv: Sequence[str] | None = None) -> int:
    """Run (or idle), sampling RSS; print the result as JSON."""
    args = sys.argv[1:] if argv is None else list(argv)
    duration_s = float(args[0])
    samples: list[tuple[float, int]] = []
    stop = threading.Event()
    start = time.monotonic()

    def sample() -> None:
        while not stop.wait(SAMPLE_PERIOD_S):
            samples.append((time.monotonic() - start, _rss_bytes()))

    sampler = threading.Thread(target=sample, daemon=True)
    sampler.start()
    if "--idle" in args:
        time.sleep(duration_s)
    else:
        run_rig(DEFAULT_SCENARIO, RunMode.REALTIME, duration_s)
    stop.set()
    sampler.join()
    print(json.dumps({"peak_rss_kib": _peak_rss_kib(), "samples": samples}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
