"""``hilbench fcc``: one emulated FCC lane as a process (normally started by ``hilbench run``)."""

from __future__ import annotations

import argparse
import sys

HELP = "run one emulated FCC lane as a process on the scenario's CAN buses"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``hilbench fcc``."""
    parser.add_argument("--lane", required=True, help="lane name (A, B, C, D)")
    parser.add_argument(
        "--scenario", required=True, help="scenario TOML path or shipped name (its FCC settings)"
    )
    parser.add_argument("--run", metavar="NAME", help="run name of the zenoh keys (scenario name)")
    parser.add_argument(
        "--zenoh-endpoint",
        metavar="EP",
        default="tcp/127.0.0.1:7447",
        help="zenoh hub of the bench: health reports and zenoh CAN buses (default %(default)s)",
    )
    parser.add_argument(
        "--channel-suffix",
        default="",
        metavar="SUFFIX",
        help="per-run suffix of the software bus channels",
    )
    parser.add_argument(
        "--clock-rate",
        type=float,
        default=1.0,
        metavar="R",
        help="the lane's clock runs R times real time (slow-clock fault: R < 1)",
    )
    parser.add_argument(
        "--start-delay",
        type=float,
        default=0.0,
        metavar="S",
        help="listen but compute nothing for the first S seconds (late start)",
    )


def run(args: argparse.Namespace) -> int:
    """Run the lane until SIGTERM/SIGINT or the parent's death; 0 on a clean stop."""
    from bench.lanes.process_lane import LaneProcessOptions, run_lane_process

    if not args.clock_rate > 0.0 or args.start_delay < 0.0:
        print(
            "hilbench fcc: error: --clock-rate must be > 0 and --start-delay >= 0",
            file=sys.stderr,
        )
        return 2
    options = LaneProcessOptions(
        lane=args.lane,
        scenario=args.scenario,
        run=args.run,
        zenoh_endpoint=args.zenoh_endpoint,
        channel_suffix=args.channel_suffix,
        clock_rate=args.clock_rate,
        start_delay_s=args.start_delay,
    )
    return run_lane_process(options, lambda line: print(line, flush=True))
