"""One CPU for the real-time loop, the others for everything else the run starts.

The bench's helper processes (CAN log writer, recording process, no-SAS shadow, no-fault
reference) run at idle priority, but that did not keep them off the loop's CPU: traced with
``perf sched`` on the 2-core machine (2026-12-18), the loop's thread sat ready for 3.8 ms
while an idle-priority helper finished its slice on the same CPU and the other CPU was idle,
and a real-time run with its helpers overran 130-200 of 10 000 cycles against 4-6 without
them, the loop waiting 0.12-0.26 s in the run queue (``summary.timing.run_queue``) against
0.01 s. So in real time, on a host with two CPUs or more, :class:`CpuSplit` keeps them apart:

* :meth:`CpuSplit.loop_side` keeps the run's thread on the loop's CPU from the run's start
  to its end: its own work (the rig's build, the warm-up, the cycles) never shares a CPU with
  a helper (with the helpers loading their libraries beside it, the default run's build and
  warm-up took 0.35 s instead of 0.1 s, 2026-12-18);
* :meth:`CpuSplit.helpers_side` moves it onto the other CPUs while it starts helper
  processes and zenoh sessions, which inherit that affinity (processes at their start,
  threads when created), and back.

The loop's CPU is ``[timing] loop_cpu`` or by default the lowest the process may use (on the
machine traced, the disk's interrupts arrive on the other one); ``[timing] pin_loop = false``
leaves the scheduler to place everything. Runs with lanes as processes are left to the
scheduler too: their lanes answer within the bench's cycle, and confined to the other CPUs
beside the helpers they answered later (``triplex_process_lanes``, 2026-12-18: 168-224
overruns of 6 000 cycles split against 78-106 not, the loop's own run-queue wait 0.02 s
against 1 s).
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager

import msgspec


def allowed_cpus() -> frozenset[int] | None:
    """The CPUs the calling thread may use, ``None`` where the system does not say."""
    if not hasattr(os, "sched_getaffinity"):
        return None
    return frozenset(os.sched_getaffinity(0))


class CpuSplit(msgspec.Struct, frozen=True):
    """The loop's CPU and the others."""

    loop: int
    others: frozenset[int]

    @classmethod
    def choose(cls, loop_cpu: int | None) -> CpuSplit | None:
        """The split of the calling thread's CPUs, the loop on ``loop_cpu`` (checked by
        ``describe``) or the lowest; ``None`` where there is nothing to split (one CPU, or
        no affinity call on this system)."""
        allowed = allowed_cpus()
        if allowed is None or len(allowed) < 2:
            return None
        loop = min(allowed) if loop_cpu is None or loop_cpu not in allowed else loop_cpu
        return cls(loop, allowed - {loop})

    @contextmanager
    def helpers_side(self) -> Iterator[None]:
        """The calling thread on the other CPUs, back to the CPUs it had at the end."""
        with _affinity(self.others):
            yield

    @contextmanager
    def loop_side(self) -> Iterator[None]:
        """The calling thread on the loop's CPU, back to the CPUs it had at the end."""
        with _affinity(frozenset({self.loop})):
            yield


@contextmanager
def _affinity(cpus: frozenset[int]) -> Iterator[None]:
    before = os.sched_getaffinity(0)
    os.sched_setaffinity(0, cpus)
    try:
        yield
    finally:
        os.sched_setaffinity(0, before)
