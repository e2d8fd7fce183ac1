"""The no-fault replay of a lockstep run: the reference its transients are measured against.

A failure's transient is the motion the failure caused, so it is measured against the same
run without the failure (``bench.fcc.transients``). In lockstep that run exists exactly: the
same scenario and seed with its faults removed, flown here on a rig of its own (lanes
inline, fresh in-process buses, nothing recorded, no network), cycle for cycle as the run
loop flies it (the loop's other work in a cycle's slack changes nothing of the plant's),
keeping every plant state. A campaign's runs that differ only in their faults share one.
"""

from __future__ import annotations

from collections.abc import Iterator

import msgspec
from msgspec.structs import replace

from bench.clock import SimClock
from bench.fcc.transients import ReferenceTrack, ReferenceValues, reference_values
from bench.run_description import RunDescription, describe
from bench.runner.rig import BenchRig
from bench.runner.stop_signals import StopRequest
from bench.scenario.model import RunMode, Scenario


class ReferenceJob(msgspec.Struct, frozen=True):
    """What a real-time run's reference process flies (``bench.runner.reference_worker``):
    the run's scenario, seed and length."""

    scenario: Scenario
    seed: int
    duration_s: float


def fly_without_faults(
    scenario: Scenario, seed: int, duration_s: float, stop: StopRequest | None = None
) -> Iterator[ReferenceValues]:
    """Fly ``scenario`` in lockstep for ``duration_s`` without its faults: its plant state
    after each step, from step 1. A noted stop signal (``stop``) ends it between two cycles,
    as it ends a run."""
    replay = describe(replace(scenario, faults=()), mode=RunMode.LOCKSTEP, seed=seed)
    clock = SimClock()
    rig = BenchRig(replay.in_process(), clock)
    try:
        dt_s = rig.schedule.dt_s
        for k in range(round(duration_s * scenario.rates.plant_hz)):
            if stop is not None:
                stop.check()
            clock.sleep_until(k * dt_s)
            rig.cycle(k)
            yield reference_values(rig.state)
    finally:
        rig.close()


def replay_without_faults(
    description: RunDescription, duration_s: float, stop: StopRequest | None = None
) -> ReferenceTrack:
    """Fly ``description``'s scenario for ``duration_s`` without its faults; its states."""
    scenario = description.scenario
    values = list(fly_without_faults(scenario, description.seed, duration_s, stop))
    return ReferenceTrack(dt_s=1.0 / scenario.rates.plant_hz, first_step=1, values=values)
