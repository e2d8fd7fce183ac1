"""The no-SAS shadow of a run, flown in a child process (``bench.runner.shadow_worker``).

The shadow depends on nothing the run does, so it need not take the run's core: its process
runs ahead on the other one, at idle priority, and hands over its ``*_nosas`` values row by
row; the run reads them when it writes its rows of ``signals.csv``, in the cycles' slack.
The values are those :class:`~bench.runner.comparison.NoSasShadow` gives in the run's own
process, bit for bit (the same code steps the same model). Should the process fail, its rows
are NaN and :attr:`ShadowProcess.failure` says why: no row of the run is lost for it.
"""

from __future__ import annotations

import math

from bench.runner.comparison import NOSAS_COLUMNS, ShadowJob
from bench.runner.helper_rows import HelperRows

WAIT_S = 1.0
"""A blocking read waits this long per try for the shadow's next rows."""
_FAILED_ROW = (math.nan,) * len(NOSAS_COLUMNS)


class ShadowProcess:
    """Starts the shadow's process on ``job`` and serves its rows in order."""

    def __init__(self, job: ShadowJob) -> None:
        self._helper = HelperRows("bench.runner.shadow_worker", job, "no-SAS shadow process")
        self._first = 0
        """Index of the oldest row held (rows are read once, in order)."""

    @property
    def pid(self) -> int:
        """The shadow process's id."""
        return self._helper.pid

    @property
    def failure(self) -> str | None:
        """Why the shadow's rows stopped coming, if they did."""
        return self._helper.failure

    def values(self, row: int, *, wait: bool) -> tuple[float, ...] | None:
        """The ``*_nosas`` values of row ``row`` (0-based; rows are asked for in order), or
        ``None`` when they have not arrived and ``wait`` is false."""
        rows = self._helper.rows
        while row - self._first >= len(rows):
            if self._helper.failure is not None:
                return _FAILED_ROW
            if not self._helper.read(WAIT_S if wait else 0.0) and not wait:
                return None
        while self._first < row:
            rows.popleft()
            self._first += 1
        value: tuple[float, ...] = rows[0]
        return value

    def close(self) -> None:
        """Stop the process (it may still be flying rows nobody wants); twice is harmless."""
        self._helper.close()
