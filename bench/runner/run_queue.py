"""How long the run loop's thread waited for a CPU while ready to run, from Linux's schedstat.

An overrun the loop timer puts down to the machine (the thread off the CPU) is either the
thread waiting on something or the CPU given to another task while the thread was ready. The
kernel keeps the second per thread (``/proc/self/task/<tid>/schedstat``: time on the CPU,
time waiting on a run queue, time slices) and counts the preemptions
(``nonvoluntary_ctxt_switches`` in ``status``): read at the loop's start and end, they say
whether other tasks took the loop's CPU (another job on the machine; the bench's own helper
processes run at idle priority and cannot). ``None`` where the files are missing (not Linux).
"""

from __future__ import annotations

import threading
from pathlib import Path

import msgspec


class RunQueueReading(msgspec.Struct, frozen=True):
    """The calling thread's run-queue wait (ns) and involuntary switches so far."""

    wait_ns: int
    involuntary_switches: int

    @classmethod
    def now(cls) -> RunQueueReading | None:
        """This thread's figures, ``None`` where the kernel does not give them."""
        task = Path(f"/proc/self/task/{threading.get_native_id()}")
        try:
            fields = (task / "schedstat").read_text().split()
            status = (task / "status").read_text()
        except OSError:
            return None
        switches = next(
            (line.split(":")[1] for line in status.splitlines() if line.startswith("nonvoluntary")),
            None,
        )
        if len(fields) < 2 or switches is None:
            return None
        return cls(int(fields[1]), int(switches))

    def since(self, start: RunQueueReading) -> dict[str, float | int]:
        """``summary.timing.run_queue``: the wait (s) and the switches from ``start`` on."""
        return {
            "wait_s": (self.wait_ns - start.wait_ns) / 1e9,
            "involuntary_switches": self.involuntary_switches - start.involuntary_switches,
        }
