"""python-can interface plugin ``interface="inprocess"``: ``virtual`` without copies or locks.

``can.Bus(interface="inprocess", channel="laneA")`` joins the in-process bus ``laneA``: like
python-can's ``virtual``, every bus on a channel in this process sees the frames the others
send (its own only with ``receive_own_messages=True``), in order, none lost. Unlike
``virtual``, which deep-copies each frame once per receiving bus and hands it over through a
locked ``queue.Queue``, a send here appends the one frame to each receiver's ``deque``.

Frames are shared, never copied or changed: every receiving bus gets the very object that was
sent, with the sender's ``timestamp``, ``channel`` and ``is_rx``. So a frame must be treated
as immutable by its sender once sent and by every receiver. The bench keeps to that: its
encoders (:mod:`links.can.canaerospace`) build a fresh frame for every send, and nothing
mutates a received frame (receivers decode it, logs read it). Code that changes a
``can.Message`` and sends it again (including ``send_periodic`` with a ``modifier_callback``)
would change the frames still queued: use ``virtual`` for it.

What that means for python-can users, where ``virtual`` differs:

* ``timestamp`` is the sender's; ``virtual`` stamps each copy with ``time.time()`` unless
  ``preserve_timestamps=True``. The bench stamps every frame with its own clock. A frame sent
  without a time stamp arrives with 0.0; that is not taken to mean "unstamped" and replaced,
  because the bench's simulated clock starts at 0.0 and stamps its first frames 0.0. Code
  that wants reception times stamps its frames, e.g. ``Message(timestamp=time.time(), ...)``.
  ``preserve_timestamps=False`` is refused rather than ignored.
* ``channel`` stays the sender's (``None`` for the bench's frames); ``virtual`` sets it to
  the channel. :attr:`InProcessBus.channel_info` names the channel.
* ``is_rx`` stays the sender's (``True``, ``can.Message``'s default), also on a bus's own
  frames when ``receive_own_messages=True``; ``virtual`` marks those ``False``.
* ``rx_queue_size`` bounds a bus's queue by dropping its oldest frames (``virtual`` makes
  the sender wait up to its send ``timeout``, then raises); unbounded by default, as there.

Threads: the send path takes no lock. It relies on ``deque.extend`` (of a list or tuple)
and ``deque.popleft`` being atomic in CPython (with the GIL), so the bench's single-threaded
loop needs none. Any number of threads may send; each bus is read
(``recv``, :meth:`InProcessBus.recv_pending`) by one thread at a time, since its wake-up flag
is its own (``can.ThreadSafeBus`` serialises readers). A thread's frames arrive in the order
it sent them (a ``send_batch`` together); frames sent by several threads at once arrive
interleaved, possibly differently on each receiving bus, as on ``virtual``. Buses may be
opened and shut down from any thread; a frame sent while a bus joins may or may not reach it.

Filters (``can_filters``, ``set_filters``) are applied in software, python-can's own
``BusABC._matches_filters`` on each frame taken off the queue; a bus without filters takes
frames straight off it.
``fileno()`` raises ``NotImplementedError``, as on ``virtual``: there is nothing to select on.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Sequence
from typing import Any

import can

__all__ = ["InProcessBus"]

_channels: dict[str | int, list[InProcessBus]] = {}
"""The buses open on each channel: the one piece of process-wide state, as ``can.Bus`` builds
a bus from nothing but a channel name and it must find the other buses on that channel. It
lives only as long as buses are open (a channel goes with its last bus); senders never read
it, each bus holding its own tuple of receivers, rebuilt here when a bus joins or leaves."""
_channels_lock = threading.Lock()
"""Guards ``_channels`` and the receiver tuples built from it: opening and shutdown only."""


def _rebuild_receivers(members: list[InProcessBus]) -> None:
    """Give each bus on a channel the tuple of buses its sends go to (under the lock)."""
    for bus in members:
        bus._receivers = tuple(
            other for other in members if other is not bus or bus.receive_own_messages
        )


class InProcessBus(can.BusABC):
    """A bus on an in-process channel, shared with every other bus on it; see the module.

    ``fd=True`` reports the CAN FD protocol (frames of either kind pass regardless, as on
    ``virtual``); ``bitrate`` and the other options ``can.Bus`` passes on are accepted and
    have no effect.
    """

    def __init__(
        self,
        channel: str | int,
        receive_own_messages: bool = False,
        rx_queue_size: int = 0,
        preserve_timestamps: bool = True,
        fd: bool = False,
        **kwargs: Any,
    ) -> None:
        if not preserve_timestamps:
            raise can.CanInitializationError(
                "inprocess CAN bus delivers frames as sent and never stamps them: "
                "set their timestamp when building them, or use interface='virtual'"
            )
        super().__init__(channel=channel, receive_own_messages=receive_own_messages, **kwargs)
        self.channel_id = channel
        self.channel_info = f"in-process CAN channel {channel}"
        self.receive_own_messages = receive_own_messages
        self._can_protocol = can.CanProtocol.CAN_FD if fd else can.CanProtocol.CAN_20
        self._queue: deque[can.Message] = deque(maxlen=rx_queue_size or None)
        self._receivers: tuple[InProcessBus, ...] = ()
        self._waiting = False
        self._wakeup = threading.Event()
        with _channels_lock:
            members = _channels.setdefault(channel, [])
            members.append(self)
            _rebuild_receivers(members)
        self._open = True

    def _closed(self) -> can.CanOperationError:
        return can.CanOperationError(f"{self.channel_info}: the bus is shut down")

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        """Queue ``msg`` itself on every receiving bus (``timeout`` unused: never waits)."""
        self.send_batch((msg,))

    def send_batch(self, frames: Sequence[can.Message]) -> None:
        """``send`` each of ``frames`` in order, one queue extension per receiving bus: a
        sender's batch (a sample's AHRS frames, a lane's commands) arrives together and in
        order, as the same sends one by one would deliver it."""
        if not self._open:
            raise self._closed()
        for bus in self._receivers:
            bus._queue.extend(frames)
            if bus._waiting:
                bus._wakeup.set()

    def recv(self, timeout: float | None = None) -> can.Message | None:
        """The next frame: on a bus without filters a waiting one is taken at once, else
        through BusABC's ``recv`` (which logs it) and :meth:`_recv_internal`."""
        queue = self._queue
        if queue and self._filters is None and self._open:
            return queue.popleft()
        return super().recv(timeout)

    def recv_pending(self) -> list[can.Message]:
        """Every frame waiting (that passes the filters), in order, without blocking.

        For a reader that takes a cycle's frames in one batch: one call instead of one
        ``recv(0.0)`` per frame. Frames sent meanwhile stay queued for the next call.
        """
        if not self._open:
            raise self._closed()
        queue = self._queue
        if not queue:
            return []
        popleft = queue.popleft
        frames = [popleft() for _ in range(len(queue))]
        if self._filters is None:
            return frames
        return [frame for frame in frames if self._matches_filters(frame)]

    def _recv_internal(self, timeout: float | None) -> tuple[can.Message | None, bool]:
        """The next frame that passes the filters, dropping those that do not on the way: so
        ``recv(0.0)`` also finds a frame queued behind filtered-out ones, where BusABC's
        loop (and so ``virtual``) gives up at the first of them."""
        deadline = None if timeout is None else time.monotonic() + timeout
        queue = self._queue
        while True:
            if not self._open:
                raise self._closed()
            while queue:
                msg = queue.popleft()
                if self._matches_filters(msg):
                    return msg, True
            remaining = None if deadline is None else deadline - time.monotonic()
            if remaining is not None and remaining <= 0.0:
                return None, True
            self._wait(remaining)

    def _wait(self, timeout: float | None) -> None:
        """Sleep until a send wakes this bus, ``timeout`` passes or the bus shuts down.

        The flag is raised before the queue (and open) are checked again, so a send (or
        shutdown) that lands after that check sees it and sets the event; a send with nobody
        waiting touches neither.
        """
        self._wakeup.clear()
        self._waiting = True
        try:
            if not self._queue and self._open:
                self._wakeup.wait(timeout)
        finally:
            self._waiting = False

    def shutdown(self) -> None:
        """Leave the channel (dropped with its last bus); a second call does nothing.

        A thread blocked in ``recv`` wakes and gets ``CanOperationError``.
        """
        super().shutdown()
        if not self._open:
            return
        self._open = False
        with _channels_lock:
            members = _channels[self.channel_id]
            members.remove(self)
            if members:
                _rebuild_receivers(members)
            else:
                del _channels[self.channel_id]
        self._receivers = ()
        self._queue.clear()
        self._wakeup.set()
