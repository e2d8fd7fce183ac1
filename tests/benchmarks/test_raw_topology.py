"""The raw ``virtual`` baselines copy the rig's topology: as many receiving bus objects per
lane channel as the lockstep rig opens (else the baseline pays for copies the rig never
makes, or the other way round)."""

from __future__ import annotations

import can.interfaces.virtual

from bench.benchmarks.rig_runs import DEFAULT_SCENARIO
from bench.benchmarks.throughput import RECEIVERS_PER_FRAME
from bench.clock import SimClock
from bench.fcc.config import load_fcc_config
from bench.paths import configs_dir
from bench.runner.rig import BenchRig
from bench.scenario.loader import load_scenario
from links.can.idmap import load_id_map
from plant.aircraft import load_aircraft


def test_each_frame_the_rig_sends_reaches_as_many_buses_as_in_the_raw_loop() -> None:
    scenario = load_scenario(DEFAULT_SCENARIO)
    rig = BenchRig(
        scenario,
        load_aircraft(scenario.aircraft, configs_dir() / "aircraft"),
        load_fcc_config(scenario.fcc, scenario.path, scenario.architecture),
        load_id_map(configs_dir() / "can" / "canaerospace.toml"),
        SimClock(),
        seed=1,
    )
    try:
        assert len(rig.bench_buses) == 3
        for bus in rig.bench_buses.values():
            assert isinstance(bus, can.interfaces.virtual.VirtualBus)
            receivers = len(can.interfaces.virtual.channels[bus.channel_id]) - 1
            assert receivers == RECEIVERS_PER_FRAME
    finally:
        rig.close()
