"""``hilbench bench``: measure the bench against baselines of the same run (issues 8, 15)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

HELP = (
    "benchmark headroom, throughput, lateness, latency, codecs, memory, scaling, the "
    "JSBSim plant and the campaign engine against baselines"
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``hilbench bench``."""
    parser.add_argument(
        "--quick", action="store_true", help="short runs (about a minute), for smoke tests"
    )
    parser.add_argument("--json", type=Path, metavar="FILE", help="also write every row as JSON")
    parser.add_argument(
        "--only",
        metavar="SECTIONS",
        help="comma-separated sections to run, from: "
        "headroom, throughput, lateness, latency, codecs, memory, scaling, jsbsim, mcap, "
        "garbage, campaign (default: all)",
    )
    parser.add_argument(
        "--realtime-repeats",
        type=int,
        metavar="N",
        help="pairs of real-time runs (rig, bare loop, alternating) the lateness medians are "
        "taken over (default: 3, --quick 1); more make them steadier on a noisy machine",
    )


def run(args: argparse.Namespace) -> int:
    """Measure the rows, print the table (and machine), optionally write JSON; exit 0 (2 on a
    bad ``--only`` or ``--realtime-repeats``)."""
    from msgspec.structs import replace

    from bench.benchmarks import FULL, QUICK, machine_info, render_table, run_suite
    from bench.benchmarks.results import host_speed_s
    from bench.benchmarks.suite import SECTIONS

    profile = QUICK if args.quick else FULL
    if args.realtime_repeats is not None:
        if args.realtime_repeats < 1:
            print(
                f"hilbench bench: --realtime-repeats {args.realtime_repeats}: need at least 1",
                file=sys.stderr,
            )
            return 2
        profile = replace(profile, realtime_repeats=args.realtime_repeats)
    only = SECTIONS if args.only is None else [p.strip() for p in args.only.split(",") if p.strip()]
    unknown = sorted(set(only) - set(SECTIONS))
    if unknown or not only:
        print(
            f"hilbench bench: --only {args.only!r}: choose from {', '.join(SECTIONS)}",
            file=sys.stderr,
        )
        return 2
    before = host_speed_s()
    rows = run_suite(profile, only)
    machine = machine_info((before, host_speed_s()))
    print(render_table(rows, machine))
    if args.json is not None:
        document = {
            "profile": profile.name,
            "realtime_repeats": profile.realtime_repeats,
            "machine": machine,
            "rows": [row.to_dict() for row in rows],
        }
        args.json.write_text(json.dumps(document, indent=2) + "\n", encoding="utf-8")
    return 0
