"""python-can buses from configuration: one bus per lane, opened and closed safely.

Any python-can interface works by name (``virtual``, ``socketcan``, ``udp_multicast``, an
installed plugin such as the bench's ``zenoh``, or hardware). A bus that cannot be opened
raises :class:`LinkConfigurationError` naming the interface and channel and saying how to fix
it, e.g. for SocketCAN::

    sudo modprobe vcan
    sudo ip link add dev vcan0 type vcan && sudo ip link set up vcan0
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from types import TracebackType
from typing import Any

import can
import msgspec

from links.can.idmap import IdMap
from links.can.inprocess_bus import InProcessBus
from links.errors import LinkClosedError, LinkConfigurationError
from links.zenoh.can_bus import ZenohBus

VCAN_RECIPE = (
    "sudo modprobe vcan && sudo ip link add dev {channel} type vcan && "
    "sudo ip link set up {channel}"
)


class BusConfig(msgspec.Struct, frozen=True):
    """How to open one bus; ``extra`` goes to the python-can interface as keyword arguments."""

    interface: str = "virtual"
    channel: str = "laneA"
    bitrate: int = 1_000_000
    receive_own_messages: bool = False
    extra: Mapping[str, Any] = msgspec.field(default_factory=dict)


def lane_bus_configs(id_map: IdMap, interface: str | None = None) -> dict[str, BusConfig]:
    """One BusConfig per lane from the ID map's ``[bus]`` table (``interface`` overrides it)."""
    return {
        lane: BusConfig(
            interface=interface or id_map.bus.interface,
            channel=id_map.bus.channels[lane],
            bitrate=id_map.bus.bitrate,
        )
        for lane in id_map.lanes
    }


def _fix_hint(config: BusConfig) -> str:
    """What to do when ``config``'s bus cannot be opened."""
    if config.interface == "socketcan":
        recipe = VCAN_RECIPE.format(channel=config.channel)
        return f"is the network interface up? For a virtual one: {recipe}"
    if config.interface == "udp_multicast":
        return (
            "needs a multicast route (e.g. `ip route add 239.0.0.0/8 dev lo`) and the "
            "msgpack package; only use it inside an isolated network namespace"
        )
    if config.interface in ("zenoh", "inprocess"):
        return "provided by hilbench (links.zenoh.can_bus); reinstall with `pip install -e .`"
    if config.interface not in can.VALID_INTERFACES:
        known = ", ".join(sorted(can.VALID_INTERFACES))
        return (
            f"no python-can interface of that name is installed; install the plugin that "
            f"provides it (e.g. `pip install python-can-{config.interface}`) or use one of: {known}"
        )
    return "check the channel name, the driver and the interface's python-can documentation"


def open_bus(config: BusConfig) -> can.BusABC:
    """Open the bus ``config`` describes, or raise LinkConfigurationError saying how to fix it.

    The bench's own ``inprocess`` buses are built directly: ``can.Bus`` would first merge in
    the user's python-can configuration (``can.rc``, ``CAN_*`` variables, ``~/.canrc``,
    read from disk for every bus, 0.7 ms each), which may set nothing a bench bus takes.
    """
    kwargs: dict[str, Any] = dict(config.extra)
    if config.receive_own_messages:
        kwargs["receive_own_messages"] = True
    try:
        if config.interface == "inprocess":
            return InProcessBus(channel=config.channel, bitrate=config.bitrate, **kwargs)
        return can.Bus(
            interface=config.interface,
            channel=config.channel,
            bitrate=config.bitrate,
            **kwargs,
        )
    except (can.CanError, OSError, ImportError, ValueError, NotImplementedError) as error:
        raise LinkConfigurationError(
            f"cannot open CAN bus interface={config.interface!r} channel={config.channel!r}: "
            f"{error}; {_fix_hint(config)}"
        ) from error


def send_frames(bus: can.BusABC, frames: Sequence[can.Message]) -> None:
    """Send ``frames`` in order: one sample for the lot on the ``zenoh`` bus, one queue
    extension per receiver on the in-process bus (their ``send_batch``), else one ``send``
    each. Receivers see the same frames either way."""
    if isinstance(bus, ZenohBus | InProcessBus):
        bus.send_batch(frames)
        return
    send = bus.send
    for frame in frames:
        send(frame)


def pending_frames(bus: can.BusABC) -> list[can.Message]:
    """Every frame waiting on ``bus``, in order, without blocking: one batch from the
    in-process bus, else ``recv(0.0)`` until it has none."""
    if isinstance(bus, InProcessBus):
        return bus.recv_pending()
    frames: list[can.Message] = []
    while (message := bus.recv(0.0)) is not None:
        frames.append(message)
    return frames


class LaneBuses:
    """One open bus per lane; a context manager that closes them all (twice is harmless).

    If one bus fails to open, the ones already opened are closed before the error propagates.
    """

    def __init__(self, configs: Mapping[str, BusConfig]) -> None:
        self._buses: dict[str, can.BusABC] = {}
        self._closed = False
        try:
            for lane, config in configs.items():
                self._buses[lane] = open_bus(config)
        except BaseException:
            self.close()
            raise

    def __enter__(self) -> LaneBuses:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()

    def __iter__(self) -> Iterator[str]:
        return iter(self._buses)

    def __len__(self) -> int:
        return len(self._buses)

    @property
    def closed(self) -> bool:
        """True once :meth:`close` ran."""
        return self._closed

    def bus(self, lane: str) -> can.BusABC:
        """The open bus of ``lane``."""
        if self._closed:
            raise LinkClosedError(f"lane buses are closed (asked for lane {lane})")
        try:
            return self._buses[lane]
        except KeyError:
            raise LinkConfigurationError(
                f"no bus for lane {lane!r} (lanes: {', '.join(self._buses)})"
            ) from None

    def close(self) -> None:
        """Shut every bus down; later calls do nothing."""
        if self._closed:
            return
        self._closed = True
        for bus in self._buses.values():
            bus.shutdown()


def undecodable_samples(bus: can.BusABC) -> int:
    """Transport samples a bus received but could not decode into a frame (the ``zenoh``
    interface counts them as ``rx_errors``; buses that cannot receive such samples: 0)."""
    count = getattr(bus, "rx_errors", 0)
    return count if isinstance(count, int) else 0
