"""The chunks of CAN frames the run hands its log writer and recording: every frame comes out
as it went in, in order, whether it was packed or passed as it is."""

from __future__ import annotations

import can
import pytest

from bench.runner.frame_records import (
    PACKED_FRAME,
    FramePacker,
    RecordItem,
    frame_fields,
    frame_messages,
)

FRAMES = [
    can.Message(timestamp=0.001, arbitration_id=0x12C, data=bytes(range(8)), is_extended_id=False),
    can.Message(timestamp=0.002, arbitration_id=0x12D, data=b"\x01\x02", is_extended_id=False),
    can.Message(timestamp=0.003, arbitration_id=0x1ABCDE, data=bytes(8), is_rx=False),
    can.Message(timestamp=0.004, arbitration_id=0x12C, dlc=8, data=b"\x01", check=False),
    can.Message(timestamp=0.005, is_error_frame=True),
    can.Message(timestamp=0.006, arbitration_id=0x7FF, is_remote_frame=True, dlc=4),
    can.Message(timestamp=0.007, arbitration_id=0x100, data=bytes(12), is_fd=True),
    can.Message(timestamp=0.008, arbitration_id=0x12C, data=bytes(8), channel="laneB"),
    can.Message(timestamp=0.009, arbitration_id=0x12D, data=bytes(8), channel="laneB"),
    can.Message(timestamp=1e9 + 0.1, arbitration_id=0x12E, data=b"\xff" * 8),
]
PACKABLE = {0, 1, 2, 7, 8, 9}
"""Classic data frames whose DLC is their data's length (a zenoh bus's carry its channel)."""


def _chunk() -> list[RecordItem]:
    packer = FramePacker()
    packer.add(2, FRAMES[:2])  # batches of packable frames of one channel make one run
    packer.add(2, FRAMES[2:4])
    packer.add(0, FRAMES[4:])
    assert packer.frames == len(FRAMES)
    return packer.take()


def test_classic_data_frames_are_packed_and_the_others_kept_in_order() -> None:
    items = _chunk()
    runs = [
        (channel, len(run) // PACKED_FRAME.size) for channel, run in items if isinstance(run, bytes)
    ]
    assert runs == [(None, 3), ("laneB", 2), (None, 1)]  # a run is one channel's
    kept = [frame for _, frame in items if isinstance(frame, can.Message)]
    assert kept == [FRAMES[i] for i in range(len(FRAMES)) if i not in PACKABLE]


def test_a_packer_starts_each_chunk_afresh() -> None:
    packer = FramePacker()
    assert packer.take() == []
    packer.add(1, FRAMES[:1])
    first = packer.take()
    packer.add(1, FRAMES[1:2])
    second = packer.take()
    assert packer.frames == 0 and packer.take() == []
    assert [len(run) for _, run in [*first, *second]] == [PACKED_FRAME.size] * 2
    assert [m.arbitration_id for _, m in frame_messages([*first, *second])] == [0x12C, 0x12D]


@pytest.mark.parametrize("index", range(len(FRAMES)))
def test_every_frame_comes_back_as_it_was(index: int) -> None:
    lane, message = list(frame_messages(_chunk()))[index]
    frame = FRAMES[index]
    assert lane == (2 if index < 4 else 0)
    assert message.equals(frame, timestamp_delta=None)  # bit for bit, time stamp too
    assert message.timestamp == frame.timestamp
    assert message.is_rx == frame.is_rx and message.channel == frame.channel


def test_the_fields_are_those_of_the_frames_sent() -> None:
    fields = list(frame_fields(_chunk()))
    assert [f[0] for f in fields] == [2] * 4 + [0] * (len(FRAMES) - 4)
    for index, (frame, (_, when, can_id, is_rx, dlc, data, message)) in enumerate(
        zip(FRAMES, fields, strict=True)
    ):
        assert (when, can_id, is_rx, dlc) == (
            frame.timestamp,
            frame.arbitration_id,
            frame.is_rx,
            frame.dlc,
        )
        assert data == bytes(frame.data)
        assert (message is None) == (index in PACKABLE)
