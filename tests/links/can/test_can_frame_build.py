"""The codec's frames are built field by field (``CanFrame.data_frame``): they must be the
very frames ``can.Message.__init__`` builds, field for field, and behave as such."""

from __future__ import annotations

import copy

import can

from links.can.canaerospace import FRAME, CanFrame


def test_a_directly_built_frame_equals_the_one_init_builds_in_every_slot() -> None:
    payload = FRAME.pack(11, 2, 7, 200, -1.5)
    fast = CanFrame.data_frame(12.25, 0x12F, payload)
    slow = CanFrame(
        timestamp=12.25, arbitration_id=0x12F, is_extended_id=False, dlc=8, data=payload
    )
    slots = [name for name in can.Message.__slots__ if name != "__weakref__"]
    assert slots  # python-can keeps its fields in slots; a new field would show up here
    for name in slots:
        assert getattr(fast, name) == getattr(slow, name), name
        assert type(getattr(fast, name)) is type(getattr(slow, name)), name
    assert fast.equals(slow)
    assert isinstance(fast.data, bytearray) and bytes(fast.data) == payload
    assert repr(fast) == repr(slow)


def test_a_directly_built_frame_copies_and_travels_like_any_frame() -> None:
    fast = CanFrame.data_frame(1.0, 300, bytes(range(8)))
    copied = copy.deepcopy(fast)
    assert copied.equals(fast) and copied.data is not fast.data
    sender = can.Bus(interface="virtual", channel="frame-build-test")
    receiver = can.Bus(interface="virtual", channel="frame-build-test")
    try:
        sender.send(fast)
        received = receiver.recv(1.0)
        assert received is not None
        assert received.equals(fast, timestamp_delta=None, check_channel=False)
    finally:
        sender.shutdown()
        receiver.shutdown()
