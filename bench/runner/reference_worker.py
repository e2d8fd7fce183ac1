"""The no-fault reference of a real-time run, flown in a child process.

``python -m bench.runner.reference_worker`` reads one pickled chunk on stdin, a
:class:`ReferenceJob`, flies the run's scenario in lockstep without its faults
(:func:`~bench.runner.reference_replay.fly_without_faults`, the same code the lockstep
replay uses) and writes its plant states as chunks of rows on stdout. It depends on nothing
the run does, so it flies ahead on the other core at idle priority. Any error is one line on
stderr and exit 1.
"""

from __future__ import annotations

import sys
from typing import IO

from bench.fcc.transients import ReferenceValues
from bench.runner.child_pipe import encode_chunk, serve_job
from bench.runner.reference_replay import ReferenceJob, fly_without_faults

ROWS_PER_CHUNK = 100
"""States handed over at a time: a tenth of a second at the default 1 kHz."""


def fly(job: ReferenceJob, stdout: IO[bytes]) -> None:
    """Every state of ``job``'s no-fault run, in chunks, in order."""
    chunk: list[ReferenceValues] = []
    for values in fly_without_faults(job.scenario, job.seed, job.duration_s):
        chunk.append(values)
        if len(chunk) == ROWS_PER_CHUNK:
            stdout.write(encode_chunk(chunk))
            stdout.flush()
            chunk = []
    if chunk:
        stdout.write(encode_chunk(chunk))
        stdout.flush()


def main() -> int:
    """Fly the job read on stdin; 0 when every state was written."""
    return serve_job(ReferenceJob, fly, "no-fault reference")


if __name__ == "__main__":
    sys.exit(main())
