"""The no-fault reference of a real-time run, flown beside it (``bench.runner.reference_worker``).

A real-time run cannot first fly itself without its faults as a lockstep run does
(``bench.runner.reference_replay``): its clock starts at once. Its reference is the same
scenario and seed flown in lockstep without the faults in a helper process on the other core
at idle priority, ahead of the run (lockstep needs a fraction of real time), its states
handed over in chunks. With the lanes in the bench's process the real-time run computes what
the lockstep run computes, cycle for cycle, so the reference is that run without its
failures; with lanes as processes or external ones it is the nearest run there is (their
frames' timing is the host's) and the transients say ``no_fault_replay`` all the same.

:class:`ReferenceProcess` is a :class:`~bench.fcc.transients.TransientReference`: the
transient meter asks whether the states up to a window's end are in (never blocking) and
compares the window when they are; at the run's end it waits :data:`FINISH_WAIT_S` at most.
Should the process fail, the states that came are used and :attr:`failure` says why.
"""

from __future__ import annotations

import time

from bench.fcc.transients import ReferenceValues
from bench.runner.helper_rows import HelperRows
from bench.runner.reference_replay import ReferenceJob
from bench.scenario.model import Scenario

FINISH_WAIT_S = 30.0
"""How long the run's end waits for the reference's last states."""


class ReferenceProcess:
    """The reference of ``scenario`` (seed ``seed``, ``duration_s`` long), arriving."""

    def __init__(self, scenario: Scenario, seed: int, duration_s: float) -> None:
        self.dt_s = 1.0 / scenario.rates.plant_hz
        self._steps = round(duration_s * scenario.rates.plant_hz)
        self._helper = HelperRows(
            "bench.runner.reference_worker",
            ReferenceJob(scenario, seed, duration_s),
            "no-fault reference process",
        )
        self._values: list[ReferenceValues] = []
        """The states from step 1 on, as they came."""

    @property
    def failure(self) -> str | None:
        """Why the reference's states stopped coming, if they did."""
        return self._helper.failure

    def _take(self) -> None:
        rows = self._helper.rows
        while rows:
            self._values.append(rows.popleft())

    def _step(self, t_s: float) -> int:
        return min(round(t_s / self.dt_s), self._steps)

    def at(self, t_s: float) -> ReferenceValues | None:
        """The reference's state at ``t_s`` (a plant step), ``None`` if it has not come."""
        index = round(t_s / self.dt_s) - 1
        return self._values[index] if 0 <= index < len(self._values) else None

    def ready_until(self, t_s: float) -> bool:
        """Whether the states up to ``t_s`` are in, or will never come (a failed process)."""
        while len(self._values) < self._step(t_s):
            if self._helper.failure is not None or not self._helper.read(0.0):
                break
            self._take()
        return len(self._values) >= self._step(t_s) or self._helper.failure is not None

    def wait_until(self, t_s: float) -> None:
        """Wait up to :data:`FINISH_WAIT_S` for the states up to ``t_s``."""
        deadline = time.monotonic() + FINISH_WAIT_S
        while not self.ready_until(t_s) and time.monotonic() < deadline:
            if self._helper.read(min(1.0, max(0.0, deadline - time.monotonic()))):
                self._take()

    def close(self) -> None:
        """Stop the process; twice is harmless."""
        self._helper.close()
