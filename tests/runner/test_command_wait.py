"""Between cycles the bench can block on the lane buses for the commands of lanes that answer
from elsewhere, stamping each on arrival (``BenchRig.receive_commands_until``)."""

from __future__ import annotations

import threading
import time

import can
import pytest

from bench.clock import WallClock
from bench.run_description import describe
from bench.runner.rig import BenchRig
from bench.scenario.loader import load_scenario
from links.can.canaerospace import LaneEncoder
from links.can.inprocess_bus import InProcessBus
from links.messages import SurfaceCommand
from plant.state import Surfaces

DELAY_S = 0.02
WAIT_S = 1.0
"""The bench's wait: long enough that a busy host's sender thread answers well inside it."""
ON_ARRIVAL_S = 0.1
"""A command stamped this soon after its send was stamped on arrival (a tenth of the wait:
a stamp taken when the wait ends would be almost the whole wait late)."""


def test_a_command_is_stamped_when_it_arrives_not_when_the_wait_ends() -> None:
    description = describe(load_scenario("triplex_pitch_sas"))
    id_map = description.id_map
    clock = WallClock()
    rig = BenchRig(description, clock)
    bus_a = rig.buses.buses["A"]
    assert isinstance(bus_a, InProcessBus)
    lane_side = can.Bus(interface="inprocess", channel=description.buses["A"].channel)
    frames = LaneEncoder(id_map, "A").encode_command(
        SurfaceCommand("A", source_seq=0, t_s=0.0, surfaces=Surfaces(0.01, 0.0, 0.0))
    )
    sent_at: list[float] = []

    def answer() -> None:
        time.sleep(DELAY_S)
        sent_at.append(clock.now())
        for frame in frames:
            lane_side.send(frame)

    try:
        start = clock.now()
        sender = threading.Thread(target=answer)
        sender.start()
        rig.receive_commands_until(start + WAIT_S)
        returned = clock.now()
        sender.join()
        assert sent_at, "the lane side never answered"
        # the newest command as of just after its send (at the wait's end it is stale)
        command = rig.commands.receivers["A"].latest_command(sent_at[0] + ON_ARRIVAL_S)
        assert command is not None
        assert command.surfaces.eta_rad == pytest.approx(0.01, abs=1e-6)
        assert returned >= start + WAIT_S
        # stamped on arrival: soon after the send, long before the wait ended
        assert sent_at[0] <= command.t_s < sent_at[0] + ON_ARRIVAL_S < start + WAIT_S
        assert rig.commands.frames_received == len(frames)
    finally:
        lane_side.shutdown()
        rig.close()
