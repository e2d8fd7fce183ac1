"""Sender or receiver process of the cross-process udp_multicast test (run inside a netns).

``receive``: opens the bus on a free port, prints ``{"port": N}``, feeds a LaneReceiver until
the test writes a line on its stdin (the sender is done) and the bus has then been idle for
``DRAIN_S``, prints the counters as JSON. (Not on idleness alone: a sender held off the CPU
for a while on a busy host is not done.) ``send PORT SAMPLES``: sends that many AHRS
samples of lane A (10 frames each), prints the last message code per ID as JSON.
"""

from __future__ import annotations

import json
import random
import select
import socket
import sys
import time
from pathlib import Path

from bench.netns import require_own_network_namespace
from links.can.bus import BusConfig, open_bus
from links.can.canaerospace import LaneEncoder
from links.can.idmap import ID_MAP_FILE_NAME, load_id_map

GROUP = "239.74.163.2"
DRAIN_S = 0.5
DEADLINE_S = 120.0


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        port: int = probe.getsockname()[1]
    return port


def _id_map_path() -> Path:
    return Path(__file__).resolve().parents[3] / "configs" / "can" / ID_MAP_FILE_NAME


def receive() -> None:
    id_map = load_id_map(_id_map_path())
    from links.can.integrity import LaneReceiver

    port = _free_udp_port()
    bus = open_bus(BusConfig(interface="udp_multicast", channel=GROUP, extra={"port": port}))
    receiver = LaneReceiver(id_map, "A")
    print(json.dumps({"port": port}), flush=True)
    received = 0
    done = False
    start = last = time.monotonic()
    try:
        while time.monotonic() - start < DEADLINE_S:
            message = bus.recv(0.1)
            now = time.monotonic()
            if not done and select.select([sys.stdin], [], [], 0.0)[0]:
                sys.stdin.readline()
                done, last = True, now
            if message is None:
                if done and now - last > DRAIN_S:
                    break
                continue
            received += 1
            last = now
            receiver.feed(message, now)
    finally:
        bus.shutdown()
    codes = {str(s.can_id): receiver.last_code(s.can_id) for s in id_map.group_signals("A", "ahrs")}
    report = {
        "received": received,
        "accepted": receiver.accepted,
        "lost_frames": receiver.lost_frames,
        "counters": receiver.counters(),
        "last_codes": codes,
    }
    print(json.dumps(report), flush=True)


def send(port: int, samples: int) -> None:
    from can_values import random_sample

    id_map = load_id_map(_id_map_path())
    encoder = LaneEncoder(id_map, "A")
    bus = open_bus(BusConfig(interface="udp_multicast", channel=GROUP, extra={"port": port}))
    rng = random.Random(99)
    last_codes: dict[str, int] = {}
    sent = 0
    try:
        for seq in range(samples):
            for frame in encoder.encode_ahrs(random_sample(rng, "A", seq), time.monotonic()):
                bus.send(frame)
                last_codes[str(frame.arbitration_id)] = frame.data[3]
                sent += 1
            time.sleep(0.0005)
    finally:
        bus.shutdown()
    print(json.dumps({"sent": sent, "last_codes": last_codes}), flush=True)


if __name__ == "__main__":
    require_own_network_namespace("can_udp_peer")  # never on the host's own network
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    if sys.argv[1] == "receive":
        receive()
    else:
        send(int(sys.argv[2]), int(sys.argv[3]))
