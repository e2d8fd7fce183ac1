"""Garbage on a running bench's live buses: an outside process joins the zenoh CAN buses and
the MAVLink port and sends malformed samples, frames no receiver may accept and broken MAVLink
at a bounded rate. The run keeps its verdict, every injected frame is accounted for by the
integrity counters of every receiver on its bus, and the run folder is complete."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path
from typing import Any

from lane_runs import free_udp_port, untimed_failures

from bench.benchmarks.live_garbage import (
    GARBAGE_REASONS,
    INJECT_S,
    RATE_HZ,
    live_garbage_scenario,
)
from bench.recording import read_events, read_signals
from bench.runner.run import RunOptions, run_scenario
from bench.scenario.loader import load_scenario
from bench.scenario.model import OverloadAction


def test_garbage_on_the_live_buses_is_counted_and_changes_nothing(
    tmp_path: Path, endpoint: str
) -> None:
    port = free_udp_port()
    peer = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "bench.benchmarks.garbage_peer",
            endpoint,
            str(port),
            str(INJECT_S),
            str(RATE_HZ),
            "7",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert peer.stdout is not None and peer.stdout.readline().strip() == "ready"
        options = RunOptions(
            out=tmp_path / "run",
            zenoh_endpoint=endpoint,
            mavlink_url=f"udpout:127.0.0.1:{port}",
            report=False,
            force=True,  # judged here on what the garbage did, not on the host's timing
            on_overload=OverloadAction.CONTINUE,
        )
        outcome = run_scenario(load_scenario(live_garbage_scenario(tmp_path)), options)
        out, err = peer.communicate(timeout=60)
    finally:
        if peer.poll() is None:
            peer.kill()
    assert peer.returncode == 0, err[-3000:]
    sent = json.loads(out.strip().splitlines()[-1])
    summary = outcome.summary
    assert not untimed_failures(summary)  # the verdict the scenario asks for, garbage or not
    assert sent["telemetry_received"] > 0
    lanes, can_summary = summary["lanes"], summary["can"]
    channels = {key.rsplit("/", 1)[1]: counts for key, counts in sent["can"].items()}
    assert len(channels) == 3
    for lane in "ABC":
        (counts,) = [c for channel, c in channels.items() if f"lane{lane}" in channel]
        frames = sum(n for kind, n in counts.items() if kind != "malformed_sample")
        malformed = counts.get("malformed_sample", 0)
        assert frames > 0 and malformed > 0
        for fcc_lane in "ABC":  # every FCC lane reads every sensor lane's bus
            rejects = lanes["rejects"][fcc_lane][lane]
            assert sum(rejects[r] for r in GARBAGE_REASONS) == frames, (fcc_lane, lane)
        bench = can_summary["rejects"][lane]  # the bench's command receiver on that bus
        assert sum(bench[r] for r in GARBAGE_REASONS) == frames, lane
        assert lanes["undecodable_samples"][lane] == malformed
        assert can_summary["undecodable_samples"][lane] == malformed
    mavlink = summary["mavlink"]
    assert mavlink["bad_crc"] >= sent["mavlink"].get("bad_crc", 0) > 0
    assert mavlink["garbage_bytes"] > 0 and mavlink["packets"] == 0  # nothing of it accepted
    # nothing non-finite reached the laws: the commands stayed finite, a vote is missing
    # only where no lane had a usable sample, and every row of the 10 s is in the folder
    table = read_signals(outcome.folder / "signals.csv")
    assert len(table.column("t_s")) == round(summary["sim_time_s"] * 100)
    assert all(math.isfinite(v) for v in table.column("eta_cmd_deg"))
    events = read_events(outcome.folder / "events.jsonl").events
    for t_s, voted in zip(table.column("t_s"), table.column("q_dps_voted"), strict=True):
        if not math.isfinite(voted):
            assert not healthy_lanes(events, float(t_s)), (t_s, voted)


def healthy_lanes(events: list[dict[str, Any]], t_s: float) -> set[str]:
    """The lanes healthy after the events up to ``t_s``.

    A vote is missing (NaN in ``signals.csv``) when no lane offered a usable sample: then
    every lane is suspect (no data) or failed. A non-finite value let into the vote would
    leave a NaN vote with the lanes healthy, since nothing compares unequal to NaN.
    """
    healthy = set("ABC")
    for event in events:
        if event["t_s"] > t_s + 1e-9:
            break
        if event["kind"] in ("lane_suspect", "lane_failed"):
            healthy.discard(event["lane"])
        elif event["kind"] == "lane_reinstated":
            healthy.add(event["lane"])
    return healthy
