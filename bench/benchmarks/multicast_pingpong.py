"""Raw CAN round trip between two processes over python-can ``udp_multicast``.

Run inside a network namespace (``netns.py`` creates it): ``python -m
bench.benchmarks.multicast_pingpong COUNT`` forks the echo process, pings it ``COUNT``
times and prints the round-trip times (us) as JSON. Each side ignores its own looped-back
frames by ID.
"""

from __future__ import annotations

import json
import multiprocessing
import socket
import sys
import time
from collections.abc import Sequence

import can

from bench.netns import NotInNamespaceError, require_own_network_namespace

GROUP = "239.74.163.2"
PING_ID = 0x100
PONG_ID = 0x101
TIMEOUT_S = 2.0
WARMUP = 20


def free_udp_port() -> int:
    """A UDP port free on 127.0.0.1 now (the multicast buses bind it on every address)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def _open(port: int) -> can.BusABC:
    return can.Bus(interface="udp_multicast", channel=GROUP, port=port, fd=False)


def _recv_id(bus: can.BusABC, can_id: int) -> can.Message | None:
    deadline = time.monotonic() + TIMEOUT_S
    while (left := deadline - time.monotonic()) > 0:
        message = bus.recv(left)
        if message is not None and message.arbitration_id == can_id:
            return message
    return None


def _echo(port: int, count: int, ready: multiprocessing.synchronize.Event) -> None:
    bus = _open(port)
    try:
        ready.set()
        for _ in range(count):
            message = _recv_id(bus, PING_ID)
            if message is None:
                return
            bus.send(can.Message(arbitration_id=PONG_ID, is_extended_id=False, data=message.data))
    finally:
        bus.shutdown()


def round_trips(count: int) -> list[float]:
    """``count`` ping-pong round trips (us) to a forked echo process (inside a netns only)."""
    require_own_network_namespace("multicast_pingpong")
    port = free_udp_port()
    context = multiprocessing.get_context("fork")
    ready = context.Event()
    echo = context.Process(target=_echo, args=(port, count + WARMUP, ready), daemon=True)
    echo.start()
    bus = _open(port)
    rtts: list[float] = []
    try:
        if not ready.wait(TIMEOUT_S):
            raise RuntimeError("echo process did not start")
        time.sleep(0.05)
        for index in range(count + WARMUP):
            payload = (index % 2**32).to_bytes(4, "little") + bytes(4)
            start = time.perf_counter()
            bus.send(can.Message(arbitration_id=PING_ID, is_extended_id=False, data=payload))
            if _recv_id(bus, PONG_ID) is None:
                raise RuntimeError(f"no reply to ping {index}")
            if index >= WARMUP:
                rtts.append((time.perf_counter() - start) * 1e6)
    finally:
        bus.shutdown()
        echo.join(TIMEOUT_S)
        if echo.is_alive():
            echo.terminate()
            echo.join()
    return rtts


def main(argv: Sequence[str] | None = None) -> int:
    """Print the round trips of ``argv[0]`` pings as a JSON list (inside a netns only)."""
    args = sys.argv[1:] if argv is None else list(argv)
    try:
        print(json.dumps(round_trips(int(args[0]))))
    except NotInNamespaceError as error:
        print(error, file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
