"""A whole campaign: plan it, open its folder, run what is not done yet, report.

Exit code: 0 when every run showed what it was expected to, 1 when some did not (or ran
into an error, or the campaign was interrupted); bad input raises for the CLI's exit 2.
"""

from __future__ import annotations

import json
import sys
from contextlib import ExitStack
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import msgspec

from bench.campaign.engine import CampaignProgress, dask_client, progress_bar, run_jobs
from bench.campaign.errors import CampaignError
from bench.campaign.folder import CAMPAIGN_FILE, CampaignFolder
from bench.campaign.loader import load_campaign
from bench.campaign.model import Campaign
from bench.campaign.plan import SELF_CONTAINED, CampaignPlan, RunJob, plan_campaign
from bench.campaign.task import row_columns

EXIT_ALL_EXPECTED = 0
EXIT_SOME_NOT = 1


class CampaignOptions(msgspec.Struct, frozen=True):
    """The command line's choices."""

    workers: int | None = None
    scheduler: str | None = None
    out: Path | None = None
    resume: bool = False
    keep_runs: bool = False
    dashboard: bool = False
    progress: bool = False
    report: bool = True


class CampaignOutcome(msgspec.Struct):
    """What a campaign produced: its record (``campaign.json``), rows, folder, exit code."""

    record: dict[str, Any]
    rows: list[dict[str, Any]]
    folder: Path
    exit_code: int


def default_folder(campaign: Campaign) -> Path:
    """``campaigns/<name>-<UTC time>``."""
    return Path("campaigns") / f"{campaign.name}-{datetime.now(UTC):%Y%m%d-%H%M%S}"


def run_campaign(name_or_path: str | Path, options: CampaignOptions) -> CampaignOutcome:
    """Load, plan and run a campaign as ``options`` say."""
    plan = plan_campaign(load_campaign(name_or_path), keep_runs=options.keep_runs)
    path = options.out or default_folder(plan.campaign)
    if options.resume:
        _check_same_campaign(path, plan.campaign.name)
    keys = {job.run_id for job in plan.jobs}
    existing = [  # of this campaign's runs
        row
        for row in CampaignFolder.existing_rows(path, resume=options.resume)
        if row["run_id"] in keys
    ]
    done = {row["run_id"] for row in existing}
    todo = [job for job in plan.jobs if job.run_id not in done]
    progress = CampaignProgress(total=len(plan.jobs), resumed=len(plan.jobs) - len(todo))
    rows = list(existing)
    with ExitStack() as stack:
        engine = None
        if todo:  # the cluster first: a wrong --scheduler leaves no folder behind
            client, info = stack.enter_context(
                dask_client(options.scheduler, options.workers, dashboard=options.dashboard)
            )
            engine = info.to_dict()
            if info.dashboard:
                print(f"hilbench campaign: Dask dashboard {info.dashboard}", file=sys.stderr)
        folder, _rows = CampaignFolder.open(
            path, row_columns(plan.campaign.axis_paths), resume=options.resume
        )
        record = campaign_record(plan, progress, engine)
        try:
            folder.write_campaign(record)
            if todo:
                _run(client, todo, folder, progress, rows, options.progress)
        except KeyboardInterrupt:
            progress.interrupted = True
        finally:
            folder.close()
            progress.ended = datetime.now(UTC).isoformat()
            record = {**record, "counts": _counts(plan, rows, progress)}
            folder.write_campaign(record)
    rows.sort(key=lambda row: int(row["index"]))
    if options.report:
        from bench.campaign.report import write_report

        write_report(path, record, rows)
    all_expected = (
        not progress.interrupted
        and len(rows) >= len(plan.jobs)
        and all(row["expected"] is True for row in rows)
    )
    return CampaignOutcome(record, rows, path, EXIT_ALL_EXPECTED if all_expected else EXIT_SOME_NOT)


def _run(
    client: Any,
    jobs: list[RunJob],
    folder: CampaignFolder,
    progress: CampaignProgress,
    rows: list[dict[str, Any]],
    bar: bool,
) -> None:
    """Run ``jobs``, adding each finished row to ``rows`` (and the progress bar)."""
    on_row, close_bar = progress_bar(progress.total, progress.resumed) if bar else (None, None)

    def collect(row: dict[str, Any]) -> None:
        rows.append(row)
        if on_row is not None:
            on_row(row)

    try:
        run_jobs(client, jobs, folder, progress, collect)
    finally:
        if close_bar is not None:
            close_bar()


def _check_same_campaign(path: Path, name: str) -> None:
    """``--resume`` continues the campaign of that name only."""
    record_path = path / CAMPAIGN_FILE
    try:
        recorded = json.loads(record_path.read_text(encoding="utf-8")).get("name")
    except (OSError, ValueError):
        return  # no readable record: the rows decide (CampaignFolder.open)
    if recorded != name:
        raise CampaignError(
            path, "--resume", f"the folder holds campaign {recorded!r}, not {name!r}"
        )


def campaign_record(
    plan: CampaignPlan, progress: CampaignProgress, engine: dict[str, Any] | None
) -> dict[str, Any]:
    """``campaign.json``: the resolved campaign, the engine, the counts, start and end."""
    campaign = plan.campaign
    return {
        "name": campaign.name,
        "description": campaign.description,
        "file": str(campaign.path),
        "scenario": str(campaign.scenario_path),
        "set": campaign.settings,
        "self_contained": SELF_CONTAINED,
        "axes": [
            {
                "path": axis.path,
                "values": list(axis.values),
                "low": axis.low,
                "high": axis.high,
                "integer": axis.integer,
            }
            for axis in campaign.axes
        ],
        "combine": {
            "method": campaign.combination.method.value,
            "n": campaign.combination.n,
            "seed": campaign.combination.seed,
        },
        "expect": {
            "default": campaign.expectations.default.describe(),
            "cases": [
                {
                    "when": {c.path: _condition_text(c) for c in case.conditions},
                    "expect": case.expectation.describe(),
                }
                for case in campaign.expectations.cases
            ],
        },
        "engine": engine,
        "counts": progress.to_dict(),
    }


def _condition_text(condition: Any) -> str:
    parts = []
    if condition.equals:
        parts.append(f"in {list(condition.equals)}")
    for name in ("below", "above", "at_most", "at_least"):
        bound = getattr(condition, name)
        if bound is not None:
            parts.append(f"{name.replace('_', ' ')} {bound:g}")
    return ", ".join(parts)


def _counts(
    plan: CampaignPlan, rows: list[dict[str, Any]], progress: CampaignProgress
) -> dict[str, Any]:
    """The counts over every row in the folder (resumed ones included)."""
    counts = progress.to_dict()
    counts.update(
        rows=len(rows),
        expected=sum(1 for row in rows if row["expected"] is True and row["verdict"] != "error"),
        unexpected=sum(1 for row in rows if row["expected"] is False and row["verdict"] != "error"),
        errors=sum(1 for row in rows if row["verdict"] == "error"),
        missing=len(plan.jobs) - len({row["run_id"] for row in rows}),
    )
    return counts
