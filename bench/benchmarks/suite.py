"""Run the benchmarks of a profile in order, with progress on stderr."""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Collection
from typing import Any

from bench.benchmarks import (
    campaign,
    codecs,
    headroom,
    jsbsim_plant,
    latency,
    lateness,
    live_garbage,
    mcap_cost,
    memory,
    scaling,
    throughput,
)
from bench.benchmarks.profile import BenchProfile
from bench.benchmarks.results import BenchRow

SECTIONS = (
    "headroom",
    "throughput",
    "lateness",
    "latency",
    "codecs",
    "memory",
    "scaling",
    "jsbsim",
    "mcap",
    "garbage",
    "campaign",
)
"""The table's parts in order (issue 15's headroom, then issue 8's rows 1-6, then issue 17's
JSBSim plant, issue 19's recording cost, issue 20's garbage on live buses and issue 16's
campaign engine); ``hilbench bench --only`` picks from them."""


def _progress(message: str) -> None:
    print(f"hilbench bench: {message}", file=sys.stderr, flush=True)


_Measure = Callable[[BenchProfile], list[BenchRow]]

_SECTIONS: dict[str, tuple[Callable[[BenchProfile], str], _Measure]] = {
    "headroom": (lambda _: "lockstep and raw, real time, start-up", headroom.measure),
    "throughput": (lambda _: "lockstep", throughput.measure),
    "codecs": (lambda _: "encode and decode rates", codecs.measure),
    "memory": (lambda p: f"{p.memory_s:g} s child + idle child", memory.measure),
    "scaling": (lambda _: "plant rates and lane counts", scaling.measure),
    "jsbsim": (lambda _: "JSBSim F-16 against its linearisation, lockstep", jsbsim_plant.measure),
    "mcap": (lambda _: "lockstep and real time, MCAP and live server on vs off", mcap_cost.measure),
    "garbage": (
        lambda _: "a stranger on the live buses; real time, with and without",
        live_garbage.measure,
    ),
    "campaign": (lambda _: "local Dask cluster of 2 and of 1, serial baseline", campaign.measure),
}
"""Each section but lateness and latency (which share a run): what its progress line says,
and its measurement."""


def run_suite(profile: BenchProfile, only: Collection[str] = SECTIONS) -> list[BenchRow]:
    """The rows of the benchmark table for ``profile``, of the ``only`` sections.

    The latency section reuses the lateness section's real-time run; asked for alone, it
    makes that run without printing its rows.
    """
    unknown = sorted(set(only) - set(SECTIONS))
    if unknown:
        raise ValueError(
            f"unknown benchmark section(s) {', '.join(unknown)}: {', '.join(SECTIONS)}"
        )
    chosen = [name for name in SECTIONS if name in only]
    start = time.monotonic()
    rows: list[BenchRow] = []
    summaries: list[dict[str, Any]] = []
    _progress(f"{profile.name} profile, {len(chosen)} section(s)")
    for index, name in enumerate(chosen, start=1):
        step = f"{index}/{len(chosen)} {name}"
        if name in ("lateness", "latency"):
            if name == "lateness" or not summaries:
                what = f"{profile.realtime_s:g} s real time x {profile.realtime_repeats}"
                _progress(f"{step} ({what})")
                late_rows, summaries = lateness.measure(profile)
                if name == "lateness":
                    rows += late_rows
            if name == "latency":
                _progress(f"{step} (ping-pongs, process lanes in a netns)")
                rows += latency.measure(profile, summaries)
            continue
        describe, measure = _SECTIONS[name]
        _progress(f"{step} ({describe(profile)})")
        rows += measure(profile)
    _progress(f"done in {time.monotonic() - start:.0f} s")
    return rows
