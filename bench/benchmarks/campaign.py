"""The campaign engine: throughput of two local Dask workers against the same runs done one
after the other in one process, and the engine's cost per task against the run's own time.

The runs are a small grid of the gyro-hardover scenario (a hardover below and above the
monitor threshold on each lane, two seeds: twelve runs of ``profile.lockstep_s``), through the
real engine: a ``LocalCluster`` on 127.0.0.1, rows recorded in a campaign folder as they
arrive. Each of ``profile.repeats`` rounds (its own fault time) flies its twelve runs
serially in this process (``run_job``, keeping its no-fault replays as a worker does), then
the same twelve on the cluster of two, timed from the first submit to the last row; the
rounds alternate so that a machine whose speed drifts slows both alike. Before the rounds
each side, and each worker, runs one job per seed untimed (imports, first-call costs and the
two replays, which a campaign's worker pays once). The cluster's start-up
(about 2 s) is in the note, and so is what the machine itself gives two busy processes in
the same rounds (a fixed workload in two processes at once against one: the host's share
of its cores moves with its other tenants, so 2.0 is not a given). The overhead row runs
all the runs on a cluster of one worker: the wall time from submit to the last row against
the sum of the runs' own wall times (measured inside the task) is what the engine adds per
task.
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from bench.benchmarks.profile import BenchProfile
from bench.benchmarks.results import BenchRow, finite
from bench.campaign.engine import CampaignProgress, dask_client, run_jobs
from bench.campaign.folder import CampaignFolder
from bench.campaign.loader import load_campaign
from bench.campaign.plan import RunJob, plan_campaign
from bench.campaign.replays import ReplayCache
from bench.campaign.task import row_columns, run_job

THROUGHPUT_TARGET = 1.8
OVERHEAD_TARGET = 0.05
WORKERS = 2
_CAMPAIGN = """
name = "bench_campaign"
scenario = "triplex_gyro_hardover"
[set]
duration_s = {duration}
"inputs.0.start_s" = 0.1
"inputs.0.duration_s" = 0.2
"faults.0.t_s" = {fault_t}
[axes]
"faults.0.magnitude" = [2.0, 20.0]
"faults.0.lane" = ["A", "B", "C"]
seed = [1, 2]
"""


def _jobs(folder: Path, profile: BenchProfile, fault_at: float) -> list[RunJob]:
    """Twelve runs with their fault at ``fault_at`` of the run (two seeds: two no-fault
    replays, whatever the fault time)."""
    path = folder / f"bench_campaign_{fault_at:g}.toml"
    path.write_text(
        _CAMPAIGN.format(duration=profile.lockstep_s, fault_t=fault_at * profile.lockstep_s),
        encoding="utf-8",
    )
    return list(plan_campaign(load_campaign(path)).jobs)


def _warm_up(client: Any, jobs: list[RunJob]) -> None:
    """Each worker runs ``jobs`` once, untimed: its imports, first calls and replays."""
    for address in client.scheduler_info()["workers"]:
        for job in jobs:
            client.submit(run_job, job, workers=[address], pure=False).result()


def _serial_s(jobs: list[RunJob], replays: ReplayCache) -> float:
    """Wall time of the jobs one after the other in this process."""
    start = time.perf_counter()
    for job in jobs:
        run_job(job, replays)
    return time.perf_counter() - start


def _engine_s(client: Any, jobs: list[RunJob], folder: Path) -> tuple[float, float]:
    """Wall time of the jobs on ``client``'s cluster (first submit to last row) and the sum
    of the runs' own wall times."""
    own: list[float] = []
    out, _existing = CampaignFolder.open(folder, row_columns(tuple(jobs[0].axes)), resume=False)
    try:
        start = time.perf_counter()
        run_jobs(
            client,
            jobs,
            out,
            CampaignProgress(total=len(jobs)),
            lambda row: own.append(float(row["wall_time_s"])),
        )
        elapsed = time.perf_counter() - start
    finally:
        out.close()
    return elapsed, sum(own)


_FIXED_WORK = "from bench.benchmarks.results import host_speed_s; print(host_speed_s())"


def _two_process_ceiling() -> float:
    """What this machine gives two busy processes at the moment: the throughput of two
    copies of the fixed pure-Python workload at once over that of one alone (2.0 on two
    free cores), each timed inside its process."""

    def copies(count: int) -> list[float]:
        processes = [
            subprocess.Popen([sys.executable, "-c", _FIXED_WORK], stdout=subprocess.PIPE, text=True)
            for _ in range(count)
        ]
        return [float(process.communicate()[0]) for process in processes]

    (alone,) = copies(1)
    return 2.0 * alone / max(copies(2))


def measure(profile: BenchProfile) -> list[BenchRow]:
    """The throughput and overhead rows."""
    serial: list[float] = []
    parallel: list[float] = []
    in_workers: list[float] = []
    ceilings: list[float] = []
    with tempfile.TemporaryDirectory(prefix="hilbench-bench-campaign-") as tmp:
        folder = Path(tmp)
        warm_up = [job for job in _jobs(folder, profile, 0.3) if job.axes["faults.0.lane"] == "A"]
        warm_up = [warm_up[0], warm_up[-1]]  # one of each seed
        rounds = [
            _jobs(folder, profile, 0.4 + 0.4 * r / profile.repeats) for r in range(profile.repeats)
        ]
        replays = ReplayCache()
        _serial_s(warm_up, replays)
        started = time.perf_counter()
        with dask_client(None, WORKERS) as (client, _info):
            start_up_s = time.perf_counter() - started
            _warm_up(client, warm_up)
            for index, jobs in enumerate(rounds):
                serial.append(_serial_s(jobs, replays))
                elapsed, own = _engine_s(client, jobs, folder / f"round-{index}")
                parallel.append(elapsed)
                in_workers.append(own)
                ceilings.append(_two_process_ceiling())
        everything = [job for jobs in rounds for job in jobs]
        with dask_client(None, 1) as (client, _info):
            _warm_up(client, warm_up)
            single_s, runs_s = _engine_s(client, everything, folder / "one")
    count = len(everything)
    serial_rate = finite(count / sum(serial))
    parallel_rate = finite(count / sum(parallel))
    ratios = sorted(s / p for s, p in zip(serial, parallel, strict=True))
    per_task_s = (single_s - runs_s) / count
    run_s = runs_s / count
    return [
        BenchRow(
            f"campaign throughput, {WORKERS} local Dask workers",
            "runs/s",
            parallel_rate,
            serial_rate,
            "the same runs serially in one process",
            f">= {THROUGHPUT_TARGET:g}x",
            parallel_rate >= THROUGHPUT_TARGET * serial_rate,
            f"{count} lockstep runs of {profile.lockstep_s:g} s in {len(rounds)} alternating "
            f"rounds (round ratios {ratios[0]:.2f}-{ratios[-1]:.2f}, median "
            f"{statistics.median(ratios):.2f}); a run took {sum(in_workers) / count:.2f} s "
            f"in a worker against {sum(serial) / count:.2f} s serially (two busy processes on "
            f"the cores); the machine's own ceiling in the same rounds, two copies of a "
            f"fixed pure-Python workload at once against one: {statistics.median(ceilings):.2f}x "
            f"({min(ceilings):.2f}-{max(ceilings):.2f}); cluster start-up {start_up_s:.1f} s "
            "not included",
        ),
        BenchRow(
            "campaign engine overhead per task (1 worker)",
            "ms",
            finite(per_task_s * 1e3),
            finite(run_s * 1e3),
            "the run's own wall time",
            f"<= {OVERHEAD_TARGET:.0%} of the run",
            per_task_s <= OVERHEAD_TARGET * run_s,
            f"{count} runs: submit to last row on one worker, minus the runs' own times, per task",
        ),
    ]
