"""A bus recorded in candump .log, ASC and BLF reads back frame for frame with can.LogReader."""

from __future__ import annotations

import random
from pathlib import Path

import can
import pytest
from can_values import random_command, random_sample

from links.can.bus import BusConfig, LaneBuses
from links.can.canaerospace import LaneEncoder
from links.can.idmap import IdMap
from links.can.logs import BusLogRecorder, read_log
from links.errors import LinkClosedError, LinkConfigurationError


def test_recorded_bus_reads_back_frame_for_frame(
    tmp_path: Path, id_map: IdMap, channel_prefix: str
) -> None:
    rng = random.Random(11)
    encoder = LaneEncoder(id_map, "A")
    config = BusConfig(channel=f"{channel_prefix}A")
    received: list[can.Message] = []
    with (
        LaneBuses({"tx": config, "rx": config}) as buses,
        BusLogRecorder(tmp_path, "laneA", formats=("log", "asc", "blf")) as recorder,
    ):
        for seq in range(40):
            frames = encoder.encode_ahrs(random_sample(rng, "A", seq), timestamp=100.0 + seq / 200)
            frames += encoder.encode_command(random_command(rng, "A", seq), timestamp=100.0)
            for frame in frames:
                buses.bus("tx").send(frame)
        while (message := buses.bus("rx").recv(0.0)) is not None:
            received.append(message)
            recorder.record(message)
    assert len(received) == 40 * 14  # 10 AHRS frames, 4 commands (the full map's collective)
    for path in recorder.paths:
        back = list(read_log(path))
        assert len(back) == len(received), path
        for original, read in zip(received, back, strict=True):
            assert read.arbitration_id == original.arbitration_id
            assert not read.is_extended_id
            assert read.dlc == original.dlc == 8
            assert bytes(read.data) == bytes(original.data)
        spans = (
            back[-1].timestamp - back[0].timestamp,
            received[-1].timestamp - received[0].timestamp,
        )
        assert spans[0] == pytest.approx(spans[1], abs=1e-3), path
    recorder.close()
    with pytest.raises(LinkClosedError):
        recorder.record(received[0])


def test_unknown_log_format_is_a_configuration_error(tmp_path: Path) -> None:
    with pytest.raises(LinkConfigurationError, match="mf4"):
        BusLogRecorder(tmp_path, "laneA", formats=("mf4",))
