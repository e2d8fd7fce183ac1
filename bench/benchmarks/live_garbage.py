"""Benchmark section ``garbage`` (issue 20): garbage on a running bench's live buses.

A stranger on the bench's network (``bench.benchmarks.garbage_peer``, its own process) joins
the zenoh CAN buses and the MAVLink port of a real-time run and sends, ``RATE_HZ`` times a
second on each channel for ``INJECT_S``, malformed samples, frames no receiver may accept and
broken MAVLink. The same run without it is the baseline. Rows: every injected frame accounted
for by every receiver on its bus; the run's verdict (its untimed criteria); the lateness p99
with and without the garbage.
"""

from __future__ import annotations

import json
import socket
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

from msgspec.structs import replace

from bench.benchmarks.profile import BenchProfile
from bench.benchmarks.results import BenchRow
from bench.benchmarks.rig_runs import MEASURED
from bench.paths import configs_dir
from bench.runner.run import run_scenario
from bench.runner.verdict import TIMING_CRITERIA
from bench.scenario.loader import load_scenario

INJECT_S = 2.0
RATE_HZ = 50.0
GARBAGE_REASONS = ("unknown_id", "wrong_dlc")
"""Why a receiver refuses the peer's well-formed frames (short DLC, extended or error frames)."""
RUN_S = 10.0


def live_garbage_scenario(folder: Path, duration_s: float = RUN_S) -> Path:
    """The default scenario on zenoh CAN buses at low rates (the garbage, not the host's
    timing, is what is judged), ``duration_s`` long, written into ``folder``."""
    text = (configs_dir() / "scenarios" / "triplex_pitch_sas.toml").read_text()
    for old, new in (
        ("duration_s = 20.0", f"duration_s = {duration_s}"),
        ("plant_hz = 1000", "plant_hz = 200"),
        ("ahrs_hz = 200", "ahrs_hz = 100"),
        ("fcc_hz = 200", "fcc_hz = 100"),
        ("compare_without_sas = true", "compare_without_sas = false"),
        # a healthy lane held off the CPU by a busy host for 50 ms (5 frames) was once
        # confirmed failed; 20 frames ride through such a stall (the garbage is judged here)
        ("[fcc.monitor]\npersistence = 5", "[fcc.monitor]\npersistence = 20"),
    ):
        text = text.replace(old, new)
    path = folder / "live_garbage.toml"
    path.write_text(
        text + '\n[links.can]\ninterface = "zenoh"\n\n[fcc.output_monitor]\npersistence = 20\n'
    )
    return path


def _free(kind: socket.SocketKind) -> int:
    with socket.socket(socket.AF_INET, kind) as probe:
        probe.bind(("127.0.0.1", 0))
        port: int = probe.getsockname()[1]
        return port


def _run(
    folder: Path, with_peer: bool, duration_s: float
) -> tuple[dict[str, Any], dict[str, Any] | None]:
    """One run of the scenario in ``folder`` (and the peer's account of what it sent)."""
    endpoint, port = f"tcp/127.0.0.1:{_free(socket.SOCK_STREAM)}", _free(socket.SOCK_DGRAM)
    peer = None
    if with_peer:
        command = [sys.executable, "-m", "bench.benchmarks.garbage_peer", endpoint, str(port)]
        peer = subprocess.Popen(
            [*command, str(INJECT_S), str(RATE_HZ), "7"],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        assert peer.stdout is not None
        peer.stdout.readline()  # "ready": its MAVLink port is bound
    try:
        options = replace(
            MEASURED,
            out=folder / ("with" if with_peer else "without"),
            zenoh_endpoint=endpoint,
            mavlink_url=f"udpout:127.0.0.1:{port}",
        )
        scenario = load_scenario(live_garbage_scenario(folder, duration_s))
        summary = run_scenario(scenario, options).summary
        if peer is None:
            return summary, None
        out, _ = peer.communicate(timeout=60)
        return summary, json.loads(out.strip().splitlines()[-1])
    finally:
        if peer is not None and peer.poll() is None:
            peer.kill()


def accounted(summary: dict[str, Any], sent: dict[str, Any]) -> tuple[int, int]:
    """(frames and samples the peer put on the CAN buses, the fewest of them any receiver on
    their bus accounted for: rejected for a garbage reason, or not decodable at all)."""
    injected = counted = 0
    lanes, bench = summary["lanes"], summary["can"]
    for key, counts in sent["can"].items():
        lane = next(name for name in summary["lanes"]["health"] if f"lane{name}" in key)
        malformed = counts.get("malformed_sample", 0)
        frames = sum(counts.values()) - malformed
        injected += frames + malformed
        receivers = [lanes["rejects"][fcc][lane] for fcc in lanes["rejects"]]
        receivers.append(bench["rejects"][lane])
        least = min(sum(r[reason] for reason in GARBAGE_REASONS) for r in receivers)
        decoded = min(lanes["undecodable_samples"][lane], bench["undecodable_samples"][lane])
        counted += min(least, frames) + min(decoded, malformed)
    return injected, counted


def _untimed_failures(summary: dict[str, Any]) -> int:
    return sum(
        1 for c in summary["criteria"] if not c["passed"] and c["name"] not in TIMING_CRITERIA
    )


def measure(profile: BenchProfile) -> list[BenchRow]:
    """The section's rows (module docstring); one run with the stranger, one without."""
    run_s = max(6.0, 2.0 * profile.realtime_s)  # the stranger's start-up and its 2 s fit
    with tempfile.TemporaryDirectory(prefix="hilbench-bench-garbage-") as tmp:
        plain, _ = _run(Path(tmp), with_peer=False, duration_s=run_s)
        summary, sent = _run(Path(tmp), with_peer=True, duration_s=run_s)
    assert sent is not None
    injected, counted = accounted(summary, sent)
    mavlink_sent = sum(sent["mavlink"].values())
    note = (
        f"{RATE_HZ:g}/s on each of 3 zenoh CAN channels and the MAVLink port for {INJECT_S:g} s "
        f"of a {run_s:g} s real-time run (plant 200 Hz); MAVLink: {mavlink_sent} bad datagrams, "
        f"bad_crc counted {summary['mavlink']['bad_crc']}, packets accepted "
        f"{summary['mavlink']['packets']}"
    )
    lateness = summary["timing"]["lateness_us"]["p99"]
    return [
        BenchRow(
            "garbage on live buses: injected frames accounted for",
            "frames",
            float(counted),
            float(injected),
            "frames the stranger put on the buses",
            "= injected",
            counted == injected,
            note + "; the fewest any receiver on each bus counted (FCC lanes' and the bench's)",
        ),
        BenchRow(
            "garbage on live buses: failed criteria (timing aside)",
            "criteria",
            float(_untimed_failures(summary)),
            float(_untimed_failures(plain)),
            "the same run without the stranger",
            "0, as without",
            _untimed_failures(summary) == 0,
            f"verdicts {summary['verdict']} / {plain['verdict']} (timing criteria judge the host)",
        ),
        BenchRow(
            "garbage on live buses: lateness p99",
            "us",
            float(lateness),
            float(plain["timing"]["lateness_us"]["p99"]),
            "the same run without the stranger",
            "",
            None,
            f"overruns {summary['timing']['overruns']} / {plain['timing']['overruns']}",
        ),
    ]
