"""The collective on the wire: a helicopter's fourth command channel and collective lever ride
on their own IDs, encoded like the surfaces; a run without a collective sends none of them."""

from __future__ import annotations

import math
import random
import struct
from typing import Any

import pytest
from can_values import random_command, random_pilot

from links.can.canaerospace import LaneEncoder
from links.can.idmap import IdMap, parse_id_map
from links.can.integrity import LaneReceiver
from links.errors import LinkConfigurationError
from links.messages import SurfaceCommand
from plant.state import Surfaces


def test_the_collective_command_is_its_own_id_in_degrees_like_the_surfaces(id_map: IdMap) -> None:
    command = SurfaceCommand("A", 7, 0.0, Surfaces(0.01, -0.02, 0.03, math.radians(1.5)))
    frames = LaneEncoder(id_map, "A").encode_command(command)
    assert [f.arbitration_id for f in frames] == [200, 201, 202, 203]
    node, data_type, service, code, wire = struct.unpack(">BBBBf", frames[3].data)
    assert (node, data_type, service, code) == (id_map.lane("A").fcc_node_id, 2, 7, 0)
    assert wire == pytest.approx(1.5, rel=2**-23)  # deg, float32
    receiver = LaneReceiver(id_map, "A")
    receiver.feed_batch(frames, 0.0)
    got = receiver.latest_command(0.0)
    assert got is not None and got.source_seq == 7
    assert got.surfaces.collective_rad == pytest.approx(math.radians(1.5), rel=2**-23)


def test_a_command_without_its_collective_frame_is_not_delivered(id_map: IdMap) -> None:
    frames = LaneEncoder(id_map, "B").encode_command(random_command(random.Random(1), "B", 3))
    receiver = LaneReceiver(id_map, "B")
    receiver.feed_batch(frames[:3], 0.0)  # eta, xi, zeta: the group is not whole yet
    assert receiver.latest_command(0.0) is None
    receiver.feed_batch(frames[3:], 0.0)
    assert receiver.latest_command(0.0) is not None


def test_without_a_collective_no_frame_goes_out_and_one_arriving_is_refused(
    id_map: IdMap,
) -> None:
    fixed_wing = id_map.with_collective(False)
    assert id_map.with_collective(True) is id_map
    command = random_command(random.Random(2), "C", 9)
    frames = LaneEncoder(fixed_wing, "C").encode_command(command)
    assert [f.arbitration_id for f in frames] == [220, 221, 222]
    pilot = LaneEncoder(fixed_wing, "C").encode_pilot_controls(random_pilot(random.Random(3)))
    assert [f.arbitration_id for f in pilot] == [400, 401, 402, 403]
    assert 223 not in fixed_wing.frame_rates("C") and 404 not in fixed_wing.frame_rates("C")
    receiver = LaneReceiver(fixed_wing, "C")
    receiver.feed_batch(frames, 0.0)
    got = receiver.latest_command(0.0)
    assert got is not None and got.surfaces.collective_rad == 0.0  # three frames: whole
    helicopter = LaneEncoder(id_map, "C").encode_command(command)
    receiver.feed_batch(helicopter[3:], 0.0)
    assert receiver.counters()["unknown_id"] == 1


def test_the_collective_signals_are_optional_but_a_surface_is_not(id_map: IdMap) -> None:
    raw: dict[str, Any] = {
        "bus": {"interface": "virtual", "bitrate": 1_000_000, "channels": {"A": "a"}},
        "lanes": {"A": {"bench_node_id": 1, "fcc_node_id": 11}},
        "groups": {"surface_commands": {"sender": "fcc", "rate_hz": 200.0, "stale_after_s": 0.1}},
        "signals": [
            {
                "name": f"{axis}_command",
                "id": 200 + index,
                "group": "surface_commands",
                "field": f"{axis}_rad",
                "unit": "deg",
                "min": -45.0,
                "max": 45.0,
            }
            for index, axis in enumerate(("eta", "xi", "zeta"))
        ],
    }
    parsed = parse_id_map(raw, id_map.source)
    assert [s.field for s in parsed.signals] == ["eta_rad", "xi_rad", "zeta_rad"]
    without_zeta = dict(raw, signals=raw["signals"][:2])
    with pytest.raises(LinkConfigurationError, match="lacks field"):
        parse_id_map(without_zeta, id_map.source)
