"""``hilbench report RUN_DIR``: (re)build a run folder's ``report.html`` and PNG plots."""

from __future__ import annotations

import argparse
from pathlib import Path

HELP = "(re)build report.html and its PNG plots from a run folder"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The run folder to report on."""
    parser.add_argument("run_dir", metavar="RUN_DIR", type=Path, help="a run folder (runs/...)")


def run(args: argparse.Namespace) -> int:
    """Build the report and print its path; a missing folder is bad input (exit 2)."""
    from bench.report import build_report  # matplotlib: loaded only to build a report

    report = build_report(args.run_dir)
    print(report)
    return 0
