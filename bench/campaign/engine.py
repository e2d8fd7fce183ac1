"""Run a campaign's jobs on Dask and record each row as it arrives.

By default a ``LocalCluster`` on 127.0.0.1: one single-threaded worker process per core,
no dashboard (``dashboard=True``: on loopback, a free port). With a scheduler address it
uses that cluster instead (``dask scheduler`` and ``dask worker`` on other machines; the
tasks carry texts, so the workers need hilbench installed and nothing else). A worker that
dies mid-run has its task rescheduled by Dask on another worker (the scheduler's
``allowed-failures``); a task that kills every worker it lands on becomes an ``error`` row.
Ctrl-C stops submitting and cancels what is left; every finished row is already on disk.

The local cluster runs with Dask's housekeeping turned down (:data:`QUIET_LOCAL_CLUSTER`): its
defaults poll every 10-100 ms (a statistical profiler on each worker, memory monitors,
event-loop ticks), which an idle cluster of two paid with 13 % of a core, taken from the runs on a
machine whose cores the runs fill; quietened, 2 %. A cluster of one's own keeps its own
configuration.
"""

from __future__ import annotations

import importlib.metadata
import logging
import os
import signal
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from datetime import UTC, datetime
from typing import Any

import msgspec

from bench.campaign.folder import CampaignFolder
from bench.campaign.plan import RunJob
from bench.errors import BenchError

CONNECT_TIMEOUT_S = 30.0
"""How long to wait for an existing scheduler and its first worker."""
TASK_RETRIES = 2
"""Retries of a task that raised out of the task function (a run's own errors do not: they
are rows); a worker's death is Dask's ``allowed-failures``, counted separately."""


QUIET_LOCAL_CLUSTER: dict[str, object] = {
    "distributed.worker.profile.enabled": False,  # a 10 ms sampler of the run's thread
    "distributed.worker.memory.monitor-interval": "1s",  # 100 ms by default
    "distributed.admin.tick.interval": "1s",  # 20 ms event-loop health checks
    "distributed.admin.tick.cycle": "5s",
    "distributed.admin.system-monitor.interval": "5s",  # 500 ms
    "distributed.admin.system-monitor.disk": False,
    "distributed.deploy.cluster-repr-interval": "10s",  # 500 ms, for notebook widgets
    "distributed.scheduler.active-memory-manager.start": False,  # tasks share no data
}
"""Dask settings of the local cluster: the runs' tasks share no data and a run's own
timing is in its row, so the cluster's sampling and monitoring are turned down."""


class ClusterError(BenchError):
    """The scheduler cannot be reached or has no workers (exit 2 from the CLI)."""


class EngineInfo(msgspec.Struct):
    """Which engine ran the campaign, for ``campaign.json``."""

    engine: str
    scheduler: str
    local: bool
    workers: int
    threads_per_worker: int | None = None
    dashboard: str | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "engine": self.engine,
            "scheduler": self.scheduler,
            "local": self.local,
            "workers": self.workers,
            "threads_per_worker": self.threads_per_worker,
            "dashboard": self.dashboard,
        }


class CampaignProgress(msgspec.Struct):
    """Counts of the campaign so far."""

    total: int
    resumed: int = 0
    done: int = 0
    expected: int = 0
    unexpected: int = 0
    errors: int = 0
    interrupted: bool = False
    started: str = msgspec.field(default_factory=lambda: datetime.now(UTC).isoformat())
    ended: str | None = None

    def count(self, row: dict[str, Any]) -> None:
        """Account one finished row."""
        self.done += 1
        if row["verdict"] == "error":
            self.errors += 1
        elif row["expected"]:
            self.expected += 1
        else:
            self.unexpected += 1

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "runs": self.total,
            "resumed": self.resumed,
            "done": self.done,
            "expected": self.expected,
            "unexpected": self.unexpected,
            "errors": self.errors,
            "interrupted": self.interrupted,
            "started": self.started,
            "ended": self.ended,
        }


@contextmanager
def dask_client(
    scheduler: str | None, workers: int | None, *, dashboard: bool = False
) -> Iterator[tuple[Any, EngineInfo]]:
    """A Dask client on a new local cluster or on ``scheduler``, and what it is."""
    import dask.config
    import distributed

    from bench.campaign.worker_setup import WarmImports

    version = f"dask.distributed {importlib.metadata.version('distributed')}"
    if scheduler is None:
        with dask.config.set(QUIET_LOCAL_CLUSTER):  # read by the cluster's parts as they start
            count = workers or os.cpu_count() or 1
            cluster = distributed.LocalCluster(
                n_workers=count,
                threads_per_worker=1,
                processes=True,
                host="127.0.0.1",
                dashboard_address="127.0.0.1:0" if dashboard else None,
                silence_logs=logging.ERROR,
            )
            try:
                with distributed.Client(cluster) as client:
                    client.register_plugin(WarmImports(local=True))
                    info = EngineInfo(
                        version,
                        cluster.scheduler_address,
                        True,
                        count,
                        1,
                        cluster.dashboard_link if dashboard else None,
                    )
                    yield client, info
            finally:
                cluster.close()
        return
    try:
        client = distributed.Client(scheduler, timeout=CONNECT_TIMEOUT_S)
    except (OSError, TimeoutError) as error:
        raise ClusterError(f"--scheduler {scheduler}: cannot connect: {error}") from error
    with client:
        try:
            client.wait_for_workers(1, timeout=CONNECT_TIMEOUT_S)
        except TimeoutError as error:
            raise ClusterError(
                f"--scheduler {scheduler}: no worker joined within {CONNECT_TIMEOUT_S:g} s"
            ) from error
        client.register_plugin(WarmImports(local=False))
        count = len(client.scheduler_info()["workers"])
        yield client, EngineInfo(version, scheduler, False, count)


RowCallback = Callable[[dict[str, Any]], None]


def run_jobs(
    client: Any,
    jobs: list[RunJob],
    folder: CampaignFolder,
    progress: CampaignProgress,
    on_row: RowCallback | None = None,
) -> None:
    """Submit every job, record each row as it finishes (any order); Ctrl-C cancels the rest
    (``progress.interrupted``) with every finished row recorded."""
    from distributed import as_completed

    from bench.campaign.task import run_job

    futures = {
        client.submit(
            run_job,
            job,
            key=f"hilbench-run-{job.index}-{job.run_id}",
            retries=TASK_RETRIES,
            pure=False,
        ): job
        for job in jobs
    }
    try:
        for future in as_completed(futures):
            row, files = _outcome(future, futures[future])
            with interrupt_deferred():  # a row is recorded whole, or not at all
                row = folder.append(row, files)
                progress.count(row)
                if on_row is not None:
                    on_row(row)
    except KeyboardInterrupt:
        progress.interrupted = True
        client.cancel(list(futures))


@contextmanager
def interrupt_deferred() -> Iterator[None]:
    """Hold a Ctrl-C (SIGINT) that comes during the block until its end, where it is raised:
    a row is never half written (in ``runs.jsonl`` but not in ``runs.csv``). Off the main
    thread, where no handler can be set, or where SIGINT is ignored, nothing changes."""
    noted: list[int] = []
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:  # a background job: no Ctrl-C
        yield
        return
    try:
        previous = signal.signal(signal.SIGINT, lambda signum, _frame: noted.append(signum))
    except ValueError:  # not the main thread
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
    if noted:
        raise KeyboardInterrupt


def _outcome(future: Any, job: RunJob) -> tuple[dict[str, Any], dict[str, bytes]]:
    """A finished future's row and files; a task Dask gave up on is an ``error`` row."""
    from bench.campaign.task import error_result

    try:
        result = future.result()
    except Exception as error:  # KilledWorker, or the task function itself failing
        result = error_result(job, f"{type(error).__name__}: {error}")
    return result.row, result.files


def progress_bar(total: int, initial: int) -> tuple[RowCallback | None, Callable[[], None]]:
    """A tqdm bar on stderr (rate and ETA) when it is a terminal, and its closer."""
    if not sys.stderr.isatty():
        return None, lambda: None
    from tqdm import tqdm

    bar = tqdm(total=total, initial=initial, unit="run", file=sys.stderr, smoothing=0.1)

    def update(_row: dict[str, Any]) -> None:
        bar.update(1)

    return update, bar.close
