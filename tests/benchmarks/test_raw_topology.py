"""The raw baselines carry the rig's traffic: as many frames per simulated second as the
lockstep rig sends and receives (else the baseline pays for frames the rig never moves, or
the other way round)."""

from __future__ import annotations

from bench.benchmarks.headroom import raw_virtual_traffic_per_sim_s
from bench.benchmarks.rig_runs import DEFAULT_SCENARIO, run_rig
from bench.run_description import describe
from bench.scenario.loader import load_scenario
from bench.scenario.model import RunMode


def test_the_raw_virtual_baseline_sends_what_the_rig_sends_and_receives() -> None:
    summary = run_rig(DEFAULT_SCENARIO, RunMode.LOCKSTEP, 1.0)
    can = summary["can"]
    sends, deliveries = raw_virtual_traffic_per_sim_s()
    assert can["frames_sent"] + can["frames_received"] == sends == 7_800
    # each frame of a channel reaches its three FCC lanes' readers (AHRS) or the bench and
    # the two other lanes (commands): three deliveries per send
    assert deliveries == 3 * sends


def test_the_default_scenario_flies_on_the_in_process_bus() -> None:
    description = describe(load_scenario(DEFAULT_SCENARIO))
    interfaces = {config.interface for config in description.buses.values()}
    assert interfaces == {"inprocess"}
    channels = [config.channel for config in description.buses.values()]
    assert len(set(channels)) == 3  # one bus per lane
    other = describe(load_scenario(DEFAULT_SCENARIO))
    assert not set(channels) & {config.channel for config in other.buses.values()}
