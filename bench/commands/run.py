"""``hilbench run``: fly a scenario against the emulated FCC and judge it."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from bench.paths import configs_dir

HELP = "run a scenario (default: triplex_pitch_sas) in lockstep or real time and judge it"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``hilbench run``."""
    shipped = sorted(path.stem for path in (configs_dir() / "scenarios").glob("*.toml"))
    parser.add_argument(
        "scenario",
        nargs="?",
        default="triplex_pitch_sas",
        help=f"scenario TOML path or shipped name: {', '.join(shipped)}; default: %(default)s",
    )
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument(
        "--lockstep",
        action="store_true",
        help="simulated time, as fast as possible (default: the scenario's mode)",
    )
    mode.add_argument(
        "--realtime",
        action="store_true",
        help="against the wall clock (default: the scenario's mode)",
    )
    parser.add_argument("--duration", type=float, metavar="S", help="override the duration (s)")
    parser.add_argument("--seed", type=int, metavar="N", help="override the scenario's seed")
    parser.add_argument(
        "--out", type=Path, metavar="DIR", help="run folder (default: runs/NAME-TIME)"
    )
    parser.add_argument("--overwrite", action="store_true", help="reuse a non-empty --out folder")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON on stdout")
    parser.add_argument(
        "--mavlink-url",
        metavar="URL",
        help="MAVLink telemetry endpoint, a pymavlink string (default: the scenario's "
        "[links.mavlink] telemetry_url, else udpout:127.0.0.1:14550)",
    )
    parser.add_argument(
        "--zenoh-endpoint",
        metavar="EP",
        help="zenoh endpoint the monitor listens on, tcp/HOST:PORT (default: the scenario's "
        "[links.zenoh] listen, else tcp/127.0.0.1:7447)",
    )
    parser.add_argument("--no-zenoh", action="store_true", help="do not publish on zenoh")
    parser.add_argument("--no-mavlink", action="store_true", help="no MAVLink telemetry")
    parser.add_argument("--no-report", action="store_true", help="skip report.html")
    parser.add_argument(
        "--no-mcap",
        action="store_true",
        help="leave run.mcap out of the run folder (default: the scenario's [recording] mcap, "
        "else recorded)",
    )
    parser.add_argument(
        "--foxglove",
        nargs="?",
        type=int,
        const=8765,
        metavar="PORT",
        help="serve the run live to Foxglove on ws://HOST:PORT, HOST the scenario's "
        "[links.foxglove] host, 127.0.0.1 by default (default port 8765; default: the "
        "scenario's [links.foxglove] enabled)",
    )
    parser.add_argument(
        "--no-warm-up",
        action="store_true",
        help="start a real-time run cold (by default 0.15 s of it runs first in lockstep on a "
        "throwaway copy of the rig, so the first cycles do not overrun, and its cycles are the "
        "capacity check's measurement; without it, lanes in the bench are not checked)",
    )
    parser.add_argument(
        "--fault-replay",
        action="store_true",
        help="a run with faults: measure each transient against the same run flown without "
        "its faults (same seed), so a failure is not blamed for a manoeuvre; lockstep flies "
        "that first, real time beside the run in a helper process on the other core (by "
        "default: from the last state before each event only)",
    )
    parser.add_argument(
        "--max-load",
        type=float,
        metavar="F",
        help="capacity check of a real-time run: refuse it (exit 2) when a cycle's p99 "
        "execution time, measured on this host before the clock starts, is above this "
        "fraction of the period (default: the scenario's [timing] max_load, else 0.7)",
    )
    parser.add_argument(
        "--on-overload",
        choices=("stop", "continue"),
        help="when a real-time run falls behind beyond recovery ([timing] max_behind_s late): "
        "stop it with verdict fail, or fly on (default: the scenario's [timing] on_overload, "
        "else stop)",
    )
    parser.add_argument(
        "--force",
        action="store_true",
        help="run even when the capacity check says this host cannot hold the rate (the run "
        "is judged as usual, timing included)",
    )


def run(args: argparse.Namespace) -> int:
    """Run the scenario; exit 0 pass, 1 fail or interrupted, 2 bad input."""
    from bench.runner.collector import collection_paused

    with collection_paused():  # the start-up makes no garbage worth a collection
        return _run(args)


def _run(args: argparse.Namespace) -> int:
    from bench.recording.jsonable import to_jsonable
    from bench.runner.run import RunOptions, run_scenario
    from bench.scenario.loader import load_scenario
    from bench.scenario.model import OverloadAction, RunMode

    scenario = load_scenario(args.scenario)
    mode = RunMode.LOCKSTEP if args.lockstep else RunMode.REALTIME if args.realtime else None
    if args.duration is not None and not args.duration > 0:
        print("hilbench run: error: --duration must be > 0", file=sys.stderr)
        return 2
    if args.max_load is not None and not 0.0 < args.max_load <= 1.0:
        print("hilbench run: error: --max-load must be > 0 and <= 1", file=sys.stderr)
        return 2
    if args.foxglove is not None and not 0 <= args.foxglove <= 65535:
        print("hilbench run: error: --foxglove PORT must be 0..65535", file=sys.stderr)
        return 2
    problem = _endpoint_problem(args.mavlink_url, args.zenoh_endpoint)
    if problem is not None:
        print(f"hilbench run: error: {problem}", file=sys.stderr)
        return 2
    options = RunOptions(
        mode=mode,
        duration_s=args.duration,
        seed=args.seed,
        out=args.out,
        overwrite=args.overwrite,
        mavlink_url=args.mavlink_url,
        zenoh_endpoint=args.zenoh_endpoint,
        zenoh=False if args.no_zenoh else None,
        mavlink=False if args.no_mavlink else None,
        progress=not args.json and sys.stderr.isatty(),
        report=not args.no_report,
        warm_up=not args.no_warm_up,
        force=args.force,
        max_load=args.max_load,
        on_overload=None if args.on_overload is None else OverloadAction(args.on_overload),
        mcap=False if args.no_mcap else None,
        foxglove_port=args.foxglove,
        fault_replay=args.fault_replay,
    )
    outcome = run_scenario(scenario, options)
    summary = outcome.summary
    if args.json:
        print(json.dumps(to_jsonable(summary), allow_nan=False))
    else:
        _print_summary(summary, outcome.folder)
    return outcome.exit_code


def _endpoint_problem(mavlink_url: str | None, zenoh_endpoint: str | None) -> str | None:
    """What is wrong with ``--mavlink-url`` or ``--zenoh-endpoint``, checked before anything
    opens; ``None`` when both are well formed (or not given)."""
    from bench.run_description import ZENOH_ENDPOINT
    from links.errors import LinkConfigurationError
    from links.mavlink.transport import check_url

    if mavlink_url is not None:
        try:
            check_url(mavlink_url)
        except LinkConfigurationError as error:
            return f"--mavlink-url: {error}"
    if zenoh_endpoint is not None and not ZENOH_ENDPOINT.fullmatch(zenoh_endpoint):
        return f"--zenoh-endpoint: {zenoh_endpoint!r} is not a zenoh endpoint (PROTOCOL/ADDRESS)"
    return None


def _print_summary(summary: dict[str, object], folder: Path) -> None:
    timing = summary["timing"]
    assert isinstance(timing, dict)
    lateness = timing["lateness_us"]
    print(f"{summary['scenario']} ({summary['mode']}): {str(summary['verdict']).upper()}")
    print(
        f"  sim {summary['sim_time_s']:.2f} s in {summary['wall_time_s']:.2f} s wall; "
        f"lateness p50 {lateness['p50']:.0f} us p99 {lateness['p99']:.0f} us "
        f"max {lateness['max']:.0f} us; overruns {timing['overruns']}"
        f" ({timing.get('overruns_machine', 0)} the machine's)"
    )
    queue = timing.get("run_queue")
    if isinstance(queue, dict) and queue["wait_s"] >= 0.001:
        print(
            f"  the loop waited {queue['wait_s']:.3f} s for a CPU other tasks held "
            f"({queue['involuntary_switches']} preemptions)"
        )
    execution, load = timing["execution_us"], timing["load"]
    print(
        f"  cycle execution p50 {execution['p50']:.0f} us p99 {execution['p99']:.0f} us "
        f"max {execution['max']:.0f} us of {timing['period_us']:.0f}; "
        f"load p50 {load['p50']:.0%} p99 {load['p99']:.0%}"
    )
    capacity = summary.get("capacity")
    if isinstance(capacity, dict):
        forced = " (forced)" if capacity["forced"] and not capacity["fits"] else ""
        print(
            f"  capacity check ({capacity['source']}): load p99 {capacity['load_p99']:.0%} "
            f"of max {capacity['max_load']:.0%}{forced}"
        )
    criteria = summary["criteria"]
    assert isinstance(criteria, list)
    for criterion in criteria:
        mark = "ok  " if criterion["passed"] else "FAIL"
        value, limit = _shown(criterion["value"]), _shown(criterion["limit"])
        line = f"  [{mark}] {criterion['name']}: {value} (limit {limit})"
        if "note" in criterion:
            line += f": {criterion['note']}"
        print(line)
    events = summary["events"]
    assert isinstance(events, list)
    for event in events:
        print(f"  t={event['t_s']:.3f} s {event['kind']} {event['lane']} {event['reason']}")
    print(f"  run folder: {folder}")


def _shown(value: object) -> str:
    """A criterion's figure for the terminal: four significant digits (``summary.json``
    keeps every digit)."""
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)
