"""The bench's command side: the FCC lanes' surface commands read back from the lane buses,
through the integrity checks, stamped on arrival (that is where latency is measured)."""

from __future__ import annotations

import select
from collections.abc import Iterable, Sequence

import can

from bench.clock import Clock
from bench.runner.bench_buses import BenchBuses
from links.can.bus import pending_frames
from links.can.idmap import IdMap
from links.can.integrity import LaneReceiver
from links.can.latency import LatencyTracker
from links.messages import SurfaceCommand

COMMAND_POLL_S = 0.0002
"""Longest wait on one lane bus in turn, for buses without a file descriptor (zenoh)."""


class CommandReceiver:
    """One integrity-checking receiver per lane bus, fed from the bench's side of the bus."""

    def __init__(
        self,
        lanes: Sequence[str],
        id_map: IdMap,
        buses: BenchBuses,
        latency: LatencyTracker,
        clock: Clock,
    ) -> None:
        self.receivers = {lane: LaneReceiver(id_map, lane, latency=latency) for lane in lanes}
        self._buses = buses
        self._clock = clock
        self._fds: dict[int, str] | None = None
        self.frames_received = 0

    def receive(self, lanes: Iterable[str] | None = None) -> None:
        """Read every command frame waiting on the lane buses (or on those of ``lanes``
        only), stamped now."""
        buses = self._buses.buses
        for lane in buses if lanes is None else lanes:
            self._take(lane, pending_frames(buses[lane]))

    def _take(self, lane: str, frames: Sequence[can.Message]) -> None:
        if not frames:
            return
        self.receivers[lane].feed_batch(frames, self._clock.now())
        self.frames_received += len(frames)
        self._buses.log_received(lane, frames)

    def receive_until(self, until_s: float) -> None:
        """Block on the lane buses until ``until_s`` (bench clock), feeding command frames as
        they arrive, so their latency is stamped on arrival rather than at the next cycle.

        Buses that have a file descriptor (``udp_multicast``, SocketCAN) are waited on
        together with ``select``; otherwise each is waited on in turn for at most
        ``COMMAND_POLL_S``.
        """
        clock = self._clock
        buses = self._buses.buses
        if self._fds is None:
            self._fds = _file_descriptors(buses)
        fds = self._fds
        while (remaining := until_s - clock.now()) > 0.0:
            if fds:
                readable, _, _ = select.select(list(fds), [], [], remaining)
                for fd in readable:
                    lane = fds[fd]
                    self._take(lane, pending_frames(buses[lane]))
                continue
            for lane, bus in buses.items():
                wait = min(until_s - clock.now(), COMMAND_POLL_S)
                if wait <= 0.0:
                    return
                message = bus.recv(wait)
                if message is not None:
                    self._take(lane, [message, *pending_frames(bus)])

    def latest(self, now: float) -> dict[str, SurfaceCommand | None]:
        """Each lane's newest complete, valid, not stale command."""
        return {lane: receiver.latest_command(now) for lane, receiver in self.receivers.items()}

    def counters(self) -> dict[str, dict[str, int]]:
        """Reject counters per lane bus."""
        return {lane: receiver.counters() for lane, receiver in self.receivers.items()}


def _file_descriptors(buses: dict[str, can.BusABC]) -> dict[int, str]:
    """``fd -> lane`` when every bus has a file descriptor to select on, else empty."""
    fds: dict[int, str] = {}
    for lane, bus in buses.items():
        try:
            fd = bus.fileno()
        except NotImplementedError:
            return {}
        if not isinstance(fd, int) or fd < 0:
            return {}
        fds[fd] = lane
    return fds
