"""The ``interface="inprocess"`` bus behaves like python-can's ``virtual``, without copies.

The back-to-back tests (after python-can's ``test/back2back_test.py``) run on both
interfaces; the tests of what is particular to ``inprocess`` (shared frames, kept time
stamps, batch reads, wake-ups) run on it alone.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator
from typing import Any

import can
import pytest

from links.can import inprocess_bus
from links.can.inprocess_bus import InProcessBus

INTERFACES = ["virtual", "inprocess"]
RECV_S = 2.0
"""Long enough for any host; a frame that is there comes back at once."""
DEADLINE_S = 10.0
"""Generous bound on waits for another thread (the host may be several times slower)."""

OpenBus = Callable[..., can.BusABC]


@pytest.fixture
def open_bus(channel_prefix: str) -> Iterator[OpenBus]:
    """``open_bus(interface, name="main", **kwargs)`` on this test's own channels; all are
    shut down at the end."""
    buses: list[can.BusABC] = []

    def open_(interface: str, name: str = "main", **kwargs: Any) -> can.BusABC:
        bus = can.Bus(interface=interface, channel=channel_prefix + name, **kwargs)
        buses.append(bus)
        return bus

    yield open_
    for bus in buses:
        bus.shutdown()


@pytest.fixture(params=INTERFACES)
def interface(request: pytest.FixtureRequest) -> str:
    name: str = request.param
    return name


@pytest.fixture
def pair(interface: str, open_bus: OpenBus) -> tuple[can.BusABC, can.BusABC]:
    """Two buses on one channel, opened as python-can's back-to-back tests open them."""
    options = {"bitrate": 500_000, "fd": True, "single_handle": True}
    return open_bus(interface, **options), open_bus(interface, **options)


def _stamped(**fields: Any) -> can.Message:
    return can.Message(timestamp=time.time(), **fields)


def _same(sent: can.Message, got: can.Message | None) -> bool:
    return got is not None and sent.equals(
        got, timestamp_delta=None, check_channel=False, check_direction=False
    )


def _drain(bus: can.BusABC) -> list[can.Message]:
    frames = []
    while (msg := bus.recv(0.0)) is not None:
        frames.append(msg)
    return frames


FRAMES = {
    "standard": dict(arbitration_id=0x100, is_extended_id=False, data=[1, 2, 3, 4, 5, 6, 7, 8]),
    "extended": dict(arbitration_id=0x123456, is_extended_id=True, data=list(range(10, 18))),
    "remote": dict(arbitration_id=0x200, is_extended_id=False, is_remote_frame=True, dlc=4),
    "dlc_3": dict(arbitration_id=0x300, is_extended_id=False, data=[4, 5, 6]),
    "empty": dict(arbitration_id=0x301, is_extended_id=False, data=[]),
    "error": dict(is_error_frame=True, arbitration_id=0x20000004, dlc=8, data=bytes(8)),
    "fd": dict(is_fd=True, is_extended_id=True, arbitration_id=0x56789, data=[0xFF] * 64),
    "fd_brs": dict(
        is_fd=True, bitrate_switch=True, is_extended_id=True, arbitration_id=0x98765, data=[7] * 48
    ),
}


# -- back to back, on both interfaces ------------------------------------------------------


@pytest.mark.parametrize("fields", FRAMES.values(), ids=FRAMES.keys())
def test_frames_travel_both_ways(pair: tuple[can.BusABC, can.BusABC], fields: Any) -> None:
    bus1, bus2 = pair
    there = _stamped(**fields)
    bus1.send(there)
    assert _same(there, bus2.recv(RECV_S))
    assert bus1.recv(0.0) is None
    back = _stamped(**{**fields, "arbitration_id": fields["arbitration_id"] + 1})
    bus2.send(back)
    assert _same(back, bus1.recv(RECV_S))
    assert bus2.recv(0.0) is None


def test_no_message_and_timeouts(pair: tuple[can.BusABC, can.BusABC]) -> None:
    bus1, _ = pair
    start = time.monotonic()
    assert bus1.recv(0.0) is None
    assert bus1.recv(0) is None
    assert time.monotonic() - start < 1.0
    start = time.monotonic()
    assert bus1.recv(0.3) is None
    assert 0.25 <= time.monotonic() - start < 0.3 + DEADLINE_S


def test_sender_stamped_time_is_absolute(pair: tuple[can.BusABC, can.BusABC]) -> None:
    bus1, bus2 = pair
    bus2.send(_stamped(arbitration_id=1))
    got = bus1.recv(RECV_S)
    assert got is not None
    assert abs(got.timestamp - time.time()) < DEADLINE_S


def test_own_frames_come_back_only_when_asked(interface: str, open_bus: OpenBus) -> None:
    plain, other = open_bus(interface), open_bus(interface)
    echoing = open_bus(interface, receive_own_messages=True)
    plain.send(_stamped(arbitration_id=1))
    echoing.send(_stamped(arbitration_id=2))
    assert [m.arbitration_id for m in _drain(plain)] == [2]
    assert [m.arbitration_id for m in _drain(other)] == [1, 2]
    assert [m.arbitration_id for m in _drain(echoing)] == [1, 2]


def test_every_receiver_gets_every_frame_in_order(interface: str, open_bus: OpenBus) -> None:
    sender = open_bus(interface)
    readers = [open_bus(interface) for _ in range(3)]
    for can_id in range(200):
        sender.send(_stamped(arbitration_id=can_id, data=[can_id % 256]))
    for reader in readers:
        assert [m.arbitration_id for m in _drain(reader)] == list(range(200))


def test_channels_do_not_leak_into_each_other(interface: str, open_bus: OpenBus) -> None:
    a1, a2 = open_bus(interface, "a"), open_bus(interface, "a")
    b1, b2 = open_bus(interface, "b"), open_bus(interface, "b")
    a1.send(_stamped(arbitration_id=0xA))
    b1.send(_stamped(arbitration_id=0xB))
    assert [m.arbitration_id for m in _drain(a2)] == [0xA]
    assert [m.arbitration_id for m in _drain(b2)] == [0xB]


FILTERS = [
    {"can_id": 0x300, "can_mask": 0x7F0, "extended": False},
    {"can_id": 0x1ABC0000, "can_mask": 0x1FFF0000, "extended": True},
]
PASSING = [0x300, 0x30F, 0x1ABC1234]


def _send_filter_traffic(sender: can.BusABC) -> None:
    for can_id, extended in [
        (0x300, False),
        (0x310, False),
        (0x30F, False),
        (0x300, True),  # right ID, wrong kind
        (0x1ABC1234, True),
        (0x1ABD1234, True),
    ]:
        sender.send(_stamped(arbitration_id=can_id, is_extended_id=extended))


def _ids_passing(bus: can.BusABC) -> list[int]:
    """The IDs of the frames ``bus`` lets through, then nothing more."""
    got = [bus.recv(RECV_S) for _ in PASSING]
    assert bus.recv(0.0) is None
    return [m.arbitration_id for m in got if m is not None]


def test_filters_given_at_open(interface: str, open_bus: OpenBus) -> None:
    sender = open_bus(interface)
    reader = open_bus(interface, can_filters=FILTERS)
    _send_filter_traffic(sender)
    assert _ids_passing(reader) == PASSING


def test_filters_set_later_and_cleared(interface: str, open_bus: OpenBus) -> None:
    sender, reader = open_bus(interface), open_bus(interface)
    reader.set_filters(FILTERS)
    _send_filter_traffic(sender)
    assert _ids_passing(reader) == PASSING
    reader.set_filters(None)
    _send_filter_traffic(sender)
    assert len(_drain(reader)) == 6


def test_filtered_recv_waits_past_frames_that_do_not_pass(
    interface: str, open_bus: OpenBus
) -> None:
    sender = open_bus(interface)
    reader = open_bus(interface, can_filters=[{"can_id": 0x123, "can_mask": 0x7FF}])
    sender.send(_stamped(arbitration_id=0x124))
    start = time.monotonic()
    assert reader.recv(0.3) is None
    assert 0.25 <= time.monotonic() - start < 0.3 + DEADLINE_S
    sender.send(_stamped(arbitration_id=0x124))
    sender.send(_stamped(arbitration_id=0x123))
    got = reader.recv(RECV_S)
    assert got is not None and got.arbitration_id == 0x123


def test_shutdown(interface: str, open_bus: OpenBus) -> None:
    closing, staying, sender = open_bus(interface), open_bus(interface), open_bus(interface)
    sender.send(_stamped(arbitration_id=1))
    closing.shutdown()
    closing.shutdown()  # a second time is harmless
    with pytest.raises(can.CanOperationError):
        closing.send(_stamped(arbitration_id=2))
    with pytest.raises(can.CanOperationError):
        closing.recv(0.0)
    sender.send(_stamped(arbitration_id=3))  # the others go on
    assert [m.arbitration_id for m in _drain(staying)] == [1, 3]


def test_fileno_is_not_implemented(pair: tuple[can.BusABC, can.BusABC]) -> None:
    with pytest.raises(NotImplementedError):
        pair[0].fileno()


def test_protocol_and_state(interface: str, open_bus: OpenBus) -> None:
    bus = open_bus(interface, bitrate=1_000_000)
    assert bus.protocol is can.CanProtocol.CAN_20
    assert bus.state is can.BusState.ACTIVE


def test_threads_sending_at_once_lose_nothing(interface: str, open_bus: OpenBus) -> None:
    senders = [open_bus(interface) for _ in range(4)]
    reader = open_bus(interface)
    per_sender = 500

    def send_all(index: int) -> None:
        for seq in range(per_sender):
            senders[index].send(_stamped(arbitration_id=index, data=seq.to_bytes(2, "big")))

    threads = [threading.Thread(target=send_all, args=(i,)) for i in range(len(senders))]
    for thread in threads:
        thread.start()
    got: list[can.Message] = []
    deadline = time.monotonic() + DEADLINE_S
    while len(got) < per_sender * len(senders) and time.monotonic() < deadline:
        msg = reader.recv(0.1)
        if msg is not None:
            got.append(msg)
    for thread in threads:
        thread.join(DEADLINE_S)
    assert len(got) == per_sender * len(senders)
    for index in range(len(senders)):
        seqs = [int.from_bytes(m.data, "big") for m in got if m.arbitration_id == index]
        assert seqs == list(range(per_sender))  # each thread's frames in the order sent


def test_notifier_and_buffered_reader(interface: str, open_bus: OpenBus) -> None:
    sender, bus = open_bus(interface), open_bus(interface)
    reader = can.BufferedReader()
    notifier = can.Notifier(bus, [reader], timeout=0.05)
    try:
        sent = [_stamped(arbitration_id=can_id) for can_id in range(20)]
        for msg in sent:
            sender.send(msg)
        got = [reader.get_message(DEADLINE_S) for _ in sent]
    finally:
        notifier.stop()
    assert all(_same(s, g) for s, g in zip(sent, got, strict=True))


def test_thread_safe_bus(interface: str, channel_prefix: str) -> None:
    channel = channel_prefix + "tsb"
    with (
        can.ThreadSafeBus(interface=interface, channel=channel) as sender,
        can.ThreadSafeBus(interface=interface, channel=channel) as reader,
    ):
        msg = _stamped(arbitration_id=0x123, is_extended_id=True, data=[254, 255, 1, 2])
        sender.send(msg)
        assert _same(msg, reader.recv(RECV_S))


def test_send_periodic(interface: str, open_bus: OpenBus) -> None:
    sender, reader = open_bus(interface), open_bus(interface)
    msg = _stamped(arbitration_id=0x55, data=[1])
    task = sender.send_periodic(msg, 0.01)
    try:
        first = reader.recv(DEADLINE_S)
        second = reader.recv(DEADLINE_S)
    finally:
        task.stop()
    assert _same(msg, first) and _same(msg, second)


# -- what is particular to inprocess ------------------------------------------------------


def test_can_bus_opens_an_inprocess_bus_with_the_options_it_passes(channel_prefix: str) -> None:
    assert "inprocess" in can.VALID_INTERFACES
    with can.Bus(
        interface="inprocess",
        channel=channel_prefix + "opts",
        bitrate=500_000,
        fd=True,
        data_bitrate=2_000_000,
        single_handle=True,
    ) as bus:
        assert isinstance(bus, InProcessBus)
        assert bus.protocol is can.CanProtocol.CAN_FD
        assert channel_prefix + "opts" in bus.channel_info


def test_receivers_get_the_very_frame_sent_untouched(open_bus: OpenBus) -> None:
    sender = open_bus("inprocess", receive_own_messages=True)
    readers = [open_bus("inprocess") for _ in range(3)]
    frame = can.Message(timestamp=0.0, arbitration_id=0x10, is_extended_id=False, data=[1])
    sender.send(frame)
    for bus in [sender, *readers]:
        got = bus.recv(0.0)
        assert got is frame
    # nothing changed on it: time stamp (0.0, as a simulated clock's first cycle), channel, rx
    assert (frame.timestamp, frame.channel, frame.is_rx) == (0.0, None, True)


def test_recv_zero_finds_frames_behind_filtered_out_ones(open_bus: OpenBus) -> None:
    # BusABC's loop, and so virtual, returns None from recv(0.0) at the first frame that
    # does not pass, leaving the ones behind it for later; a drain loop would stop there
    sender = open_bus("inprocess")
    reader = open_bus("inprocess", can_filters=FILTERS)
    _send_filter_traffic(sender)
    assert [m.arbitration_id for m in _drain(reader)] == PASSING


def test_refuses_to_stamp(channel_prefix: str) -> None:
    with pytest.raises(can.CanInitializationError, match="timestamp"):
        can.Bus(interface="inprocess", channel=channel_prefix + "x", preserve_timestamps=False)


def test_recv_pending_takes_every_waiting_frame_in_order(open_bus: OpenBus) -> None:
    sender = open_bus("inprocess")
    reader = open_bus("inprocess")
    assert isinstance(reader, InProcessBus)
    assert reader.recv_pending() == []
    sent = [_stamped(arbitration_id=can_id) for can_id in range(10)]
    for msg in sent:
        sender.send(msg)
    got = reader.recv_pending()
    assert len(got) == len(sent) and all(g is s for g, s in zip(got, sent, strict=True))
    assert reader.recv(0.0) is None
    reader.set_filters(FILTERS)
    _send_filter_traffic(sender)
    assert [m.arbitration_id for m in reader.recv_pending()] == PASSING
    reader.shutdown()
    with pytest.raises(can.CanOperationError):
        reader.recv_pending()


def test_send_batch_delivers_like_sends_one_by_one(open_bus: OpenBus) -> None:
    sender = open_bus("inprocess", receive_own_messages=True)
    readers = [open_bus("inprocess") for _ in range(2)]
    bounded = open_bus("inprocess", rx_queue_size=3)
    assert isinstance(sender, InProcessBus)
    first = [_stamped(arbitration_id=can_id) for can_id in range(4)]
    single = _stamped(arbitration_id=0x50)
    second = [_stamped(arbitration_id=can_id) for can_id in range(0x60, 0x62)]
    sender.send_batch(first)
    sender.send(single)
    sender.send_batch(second)
    sender.send_batch([])
    sent = [*first, single, *second]
    for bus in [sender, *readers]:
        got = _drain(bus)
        assert len(got) == len(sent) and all(g is s for g, s in zip(got, sent, strict=True))
    assert [m.arbitration_id for m in _drain(bounded)] == [0x50, 0x60, 0x61]
    sender.shutdown()
    with pytest.raises(can.CanOperationError):
        sender.send_batch(first)


def test_send_batch_wakes_a_blocked_recv(open_bus: OpenBus) -> None:
    sender = open_bus("inprocess")
    reader = open_bus("inprocess")
    assert isinstance(sender, InProcessBus) and isinstance(reader, InProcessBus)
    result: list[can.Message | None] = []
    thread = threading.Thread(target=lambda: result.append(reader.recv(timeout=60.0)))
    thread.start()
    _wait_until(lambda: reader._waiting)
    frames = [_stamped(arbitration_id=can_id) for can_id in (1, 2)]
    sender.send_batch(frames)
    thread.join(DEADLINE_S)
    assert not thread.is_alive()
    assert result == [frames[0]] and reader.recv(0.0) is frames[1]


def test_rx_queue_size_drops_the_oldest(open_bus: OpenBus) -> None:
    sender = open_bus("inprocess")
    reader = open_bus("inprocess", rx_queue_size=3)
    for can_id in range(5):
        sender.send(_stamped(arbitration_id=can_id))
    assert [m.arbitration_id for m in _drain(reader)] == [2, 3, 4]


def test_the_channel_goes_with_its_last_bus(channel_prefix: str) -> None:
    channel = channel_prefix + "gone"
    first = can.Bus(interface="inprocess", channel=channel)
    second = can.Bus(interface="inprocess", channel=channel)
    first.shutdown()
    assert channel in inprocess_bus._channels
    second.shutdown()
    assert channel not in inprocess_bus._channels


def _wait_until(condition: Callable[[], bool]) -> None:
    deadline = time.monotonic() + DEADLINE_S
    while not condition():
        assert time.monotonic() < deadline, "condition not met in time"
        time.sleep(0.001)


def test_a_blocked_recv_is_woken_by_a_send_from_another_thread(open_bus: OpenBus) -> None:
    sender = open_bus("inprocess")
    reader = open_bus("inprocess")
    assert isinstance(reader, InProcessBus)
    result: list[tuple[can.Message | None, float]] = []

    def receive() -> None:
        msg = reader.recv(timeout=60.0)  # a lost wake-up would sleep this long
        result.append((msg, time.monotonic()))

    thread = threading.Thread(target=receive)
    thread.start()
    _wait_until(lambda: reader._waiting)  # it is blocked: the send must wake it
    frame = _stamped(arbitration_id=0x42)
    sent_at = time.monotonic()
    sender.send(frame)
    thread.join(DEADLINE_S)
    assert not thread.is_alive()
    ((got, woke_at),) = result
    assert got is frame
    assert woke_at - sent_at < DEADLINE_S


def test_shutdown_wakes_a_blocked_recv(open_bus: OpenBus) -> None:
    reader = open_bus("inprocess")
    assert isinstance(reader, InProcessBus)
    errors: list[BaseException] = []

    def receive() -> None:
        try:
            reader.recv(timeout=60.0)
        except can.CanOperationError as error:
            errors.append(error)

    thread = threading.Thread(target=receive)
    thread.start()
    _wait_until(lambda: reader._waiting)
    reader.shutdown()
    thread.join(DEADLINE_S)
    assert not thread.is_alive() and len(errors) == 1
