"""Raw AHRS-and-commands traffic between four processes over python-can ``udp_multicast``.

The baseline of the across-process latency row with the rig's own traffic and topology but no
bench code: one bus (group and port) per lane, the bench-side process sends ten AHRS frames on
each, three lane processes each listen to all three buses and, once they hold the thirty
frames of a sample, answer with three command frames on their own bus. The time from the
first AHRS frame sent to a lane's third command frame received is that lane's round trip.
Run inside a network namespace (``netns.py`` creates it): ``python -m
bench.benchmarks.multicast_exchange COUNT`` prints ``{lane: [us, ...]}`` as JSON.
"""

from __future__ import annotations

import json
import multiprocessing
import select
import sys
import time
from collections.abc import Sequence
from multiprocessing.synchronize import Event

import can

from bench.benchmarks.multicast_pingpong import free_udp_port
from bench.netns import NotInNamespaceError, require_own_network_namespace

LANES = ("A", "B", "C")
GROUPS = {"A": "239.74.163.21", "B": "239.74.163.22", "C": "239.74.163.23"}
AHRS_FRAMES = 10
COMMAND_FRAMES = 3
AHRS_ID = 300
COMMAND_ID = 200
TIMEOUT_S = 2.0
WARMUP = 20


class ExchangeLostError(RuntimeError):
    """A frame of the exchange never arrived (``udp_multicast`` does not guarantee delivery)."""


def _open_buses(ports: dict[str, int]) -> dict[str, can.BusABC]:
    return {
        lane: can.Bus(interface="udp_multicast", channel=GROUPS[lane], port=port, fd=False)
        for lane, port in ports.items()
    }


def _frame(can_id: int, index: int) -> can.Message:
    return can.Message(
        arbitration_id=can_id, is_extended_id=False, data=index.to_bytes(4, "big") + bytes(4)
    )


def _index(message: can.Message) -> int:
    return int.from_bytes(message.data[:4], "big")


def _drain_ready(fds: dict[int, can.BusABC], deadline: float) -> list[can.Message]:
    """The frames waiting on whichever buses are readable before ``deadline``."""
    left = deadline - time.monotonic()
    if left <= 0.0:
        raise ExchangeLostError("timed out")
    readable, _, _ = select.select(list(fds), [], [], left)
    messages = []
    for fd in readable:
        bus = fds[fd]
        while (message := bus.recv(0.0)) is not None:
            messages.append(message)
    return messages


def _lane(lane: str, ports: dict[str, int], count: int, ready: Event) -> None:
    """One lane process: wait for each sample's 30 frames, answer with 3 on its own bus."""
    buses = _open_buses(ports)
    fds = {bus.fileno(): bus for bus in buses.values()}
    first_command = COMMAND_ID + COMMAND_FRAMES * LANES.index(lane)
    try:
        ready.set()
        for index in range(count):
            got = 0
            deadline = time.monotonic() + TIMEOUT_S
            while got < AHRS_FRAMES * len(LANES):
                for message in _drain_ready(fds, deadline):
                    can_id = message.arbitration_id
                    if AHRS_ID <= can_id < AHRS_ID + AHRS_FRAMES and _index(message) == index:
                        got += 1
            for offset in range(COMMAND_FRAMES):
                buses[lane].send(_frame(first_command + offset, index))
    except ExchangeLostError:
        return
    finally:
        for bus in buses.values():
            bus.shutdown()


def exchanges(count: int) -> dict[str, list[float]]:
    """``count`` exchanges with three forked lane processes; per lane, the round trips (us).
    Inside a test network namespace only."""
    require_own_network_namespace("multicast_exchange")
    ports = {lane: free_udp_port() for lane in LANES}
    context = multiprocessing.get_context("fork")
    ready = [context.Event() for _ in LANES]
    lanes = [
        context.Process(target=_lane, args=(lane, ports, count + WARMUP, event), daemon=True)
        for lane, event in zip(LANES, ready, strict=True)
    ]
    for process in lanes:
        process.start()
    buses = _open_buses(ports)
    fds = {bus.fileno(): bus for bus in buses.values()}
    times: dict[str, list[float]] = {lane: [] for lane in LANES}
    try:
        if not all(event.wait(TIMEOUT_S) for event in ready):
            raise ExchangeLostError("a lane process did not start")
        time.sleep(0.05)
        for index in range(count + WARMUP):
            start = time.perf_counter()
            for bus in buses.values():
                for offset in range(AHRS_FRAMES):
                    bus.send(_frame(AHRS_ID + offset, index))
            answers = dict.fromkeys(LANES, 0)
            done: dict[str, float] = {}
            deadline = time.monotonic() + TIMEOUT_S
            while len(done) < len(LANES):
                for message in _drain_ready(fds, deadline):
                    slot = message.arbitration_id - COMMAND_ID
                    if 0 <= slot < COMMAND_FRAMES * len(LANES) and _index(message) == index:
                        lane = LANES[slot // COMMAND_FRAMES]
                        answers[lane] += 1
                        if answers[lane] == COMMAND_FRAMES:
                            done[lane] = time.perf_counter()
            if index >= WARMUP:
                for lane, finished in done.items():
                    times[lane].append((finished - start) * 1e6)
    finally:
        for bus in buses.values():
            bus.shutdown()
        for process in lanes:
            process.join(TIMEOUT_S)
            if process.is_alive():
                process.terminate()
                process.join()
    return times


def main(argv: Sequence[str] | None = None) -> int:
    """Print the per-lane round trips of ``argv[0]`` exchanges as JSON (inside a netns only)."""
    args = sys.argv[1:] if argv is None else list(argv)
    try:
        result = exchanges(int(args[0]))
    except NotInNamespaceError as error:
        print(error, file=sys.stderr)
        return 2
    except ExchangeLostError as error:
        print(f"multicast_exchange: {error}", file=sys.stderr)
        return 1
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
