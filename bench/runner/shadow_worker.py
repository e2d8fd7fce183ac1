"""The no-SAS shadow's process: the same aircraft flown on the pilot's inputs alone.

``python -m bench.runner.shadow_worker`` reads one pickled chunk on stdin, a
:class:`ShadowJob`, flies :class:`~bench.runner.comparison.NoSasShadow` step by step for the
whole run and writes, for every recorded step, the shadow's ``signals.csv`` values
(:func:`~bench.runner.comparison.nosas_values`) as chunks of rows on stdout. The shadow
depends on nothing the run does, so it runs ahead on the other core, at idle priority;
the run reads the rows as it writes its own. Any error is one line on stderr and exit 1.
"""

from __future__ import annotations

import sys
from typing import IO

from bench.paths import configs_dir
from bench.runner.child_pipe import encode_chunk, serve_job
from bench.runner.comparison import NoSasShadow, ShadowJob, nosas_values
from plant.aircraft import load_aircraft

ROWS_PER_CHUNK = 25
"""Rows handed over at a time: a quarter of a second of rows at the default 100 Hz."""


def fly(job: ShadowJob, stdout: IO[bytes]) -> None:
    """Every row of ``job``, in chunks, in order."""
    aircraft = load_aircraft(job.aircraft, configs_dir() / "aircraft")
    shadow = NoSasShadow(aircraft, job.inputs, job.dt_s)
    chunk: list[tuple[float, ...]] = []
    for row in range(1, job.rows + 1):
        shadow.catch_up(row * job.record_every)
        chunk.append(nosas_values(shadow.state))
        if len(chunk) == ROWS_PER_CHUNK or row == job.rows:
            stdout.write(encode_chunk(chunk))
            stdout.flush()
            chunk = []


def main() -> int:
    """Fly the job read on stdin; 0 when every row was written."""
    return serve_job(ShadowJob, fly, "no-SAS shadow")


if __name__ == "__main__":
    sys.exit(main())
