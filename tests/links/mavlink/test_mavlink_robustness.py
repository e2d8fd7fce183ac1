"""Garbage, malformed and mis-signed input into both endpoints: no crash, right counters, and the
next valid packet is still handled. Also the signing-key loader."""

from __future__ import annotations

import hashlib
import random
import socket
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import common as mavlink2

from links.errors import LinkConfigurationError
from links.mavlink import (
    HilConfig,
    HilEndpoint,
    ParameterSpec,
    ParameterTable,
    SigningConfig,
    TelemetryConfig,
    VehicleTelemetry,
    load_signing_key,
)
from links.mavlink.framing import ParserCounters
from links.mavlink.signing import signing_timestamp_now

KEY = hashlib.sha256(b"bench key").digest()
WRONG_KEY = hashlib.sha256(b"not the key").digest()
MAGIC = (0xFD, 0xFE)
N = 5


class Sender:
    """Encodes packets as a peer would, optionally signed with ``key``."""

    def __init__(self, key: bytes | None) -> None:
        self.mav = mavlink2.MAVLink(None, srcSystem=255, srcComponent=190)
        if key is not None:
            self.mav.signing.secret_key = key
            self.mav.signing.sign_outgoing = True
            self.mav.signing.link_id = 1
            self.mav.signing.timestamp = signing_timestamp_now()

    def clean(self, make: Callable[[], object]) -> bytes:
        """A packet with no start byte after its first (so counts are exact)."""
        while True:
            packet = bytes(make().pack(self.mav))  # type: ignore[attr-defined]
            if not any(b in MAGIC for b in packet[1:]):
                return packet


@dataclass
class Harness:
    """One endpoint under attack: how to send to it, pump it, and probe it.

    Probe packets carry no start byte after their first, so a refused one cannot leave a
    second candidate frame behind and every counter below is exact.
    """

    send: Callable[[bytes], object]
    pump: Callable[[], object]
    counters: Callable[[], ParserCounters]
    probe: Callable[[Sender, int], bytes]
    handled: Callable[[int], bool]
    datagram: bool

    def deliver(self, packet: bytes) -> None:
        self.send(packet)
        time.sleep(0.01)
        self.pump()

    def probe_handled(self, sender: Sender, tag: int) -> bool:
        self.send(self.probe(sender, tag))
        deadline = time.monotonic() + 30.0
        while time.monotonic() < deadline:
            self.pump()
            if self.handled(tag):
                return True
            time.sleep(0.005)
        return False


def telemetry_harness() -> Iterator[Harness]:
    table = ParameterTable([ParameterSpec(f"P{i}", float(i)) for i in range(200)])
    telemetry = VehicleTelemetry(
        TelemetryConfig(url="udpin:127.0.0.1:0", signing=SigningConfig(KEY)),
        table,
        lambda request: True,
    )
    peer = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    peer.setblocking(False)
    address = telemetry.transport.local_address()
    replies: set[str] = set()
    checker = mavlink2.MAVLink(None)
    checker.signing.secret_key = KEY

    def pump() -> None:
        telemetry.poll(time.monotonic())
        while True:
            try:
                data = peer.recv(65536)
            except BlockingIOError:
                return
            for m in checker.parse_buffer(data) or []:
                if m.get_type() == "PARAM_VALUE" and m._signed:
                    replies.add(m.param_id)

    def probe(sender: Sender, tag: int) -> bytes:
        return sender.clean(lambda: mavlink2.MAVLink_param_request_read_message(1, 1, b"", tag))

    yield Harness(
        send=lambda data: peer.sendto(data, address),
        pump=pump,
        counters=lambda: telemetry.link.counters,
        probe=probe,
        handled=lambda tag: f"P{tag}" in replies,
        datagram=True,
    )
    telemetry.close()
    peer.close()


def hil_harness() -> Iterator[Harness]:
    endpoint = HilEndpoint(HilConfig(port=0, signing=SigningConfig(KEY)))
    peer = socket.create_connection(endpoint.address)
    assert endpoint.wait_for_autopilot(30.0)

    def probe(sender: Sender, tag: int) -> bytes:
        controls = [0.1] * 16
        return sender.clean(
            lambda: mavlink2.MAVLink_hil_actuator_controls_message(tag, controls, 0, 1)
        )

    def handled(tag: int) -> bool:
        return endpoint.latest is not None and endpoint.latest.time_usec == tag

    yield Harness(
        send=peer.sendall,
        pump=endpoint.poll,
        counters=lambda: endpoint.link.counters,
        probe=probe,
        handled=handled,
        datagram=False,
    )
    endpoint.close()
    peer.close()


@pytest.fixture(params=["telemetry", "hil"])
def harness(request: pytest.FixtureRequest) -> Iterator[Harness]:
    factory = telemetry_harness if request.param == "telemetry" else hil_harness
    yield from factory()


def test_one_megabyte_of_random_bytes(harness: Harness) -> None:
    rng = random.Random(4)
    garbage = rng.randbytes(1 << 20)
    for offset in range(0, len(garbage), 1024):
        harness.send(garbage[offset : offset + 1024])
        if offset % (64 * 1024) == 0:
            time.sleep(0.002)
            harness.pump()
    time.sleep(0.05)
    harness.pump()
    counters = harness.counters()
    assert counters.garbage_bytes > 500_000
    assert counters.packets == 0  # nothing in the noise passed CRC and signature
    assert harness.probe_handled(Sender(KEY), 7)


def test_malformed_and_mis_signed_packets(harness: Harness) -> None:
    good = Sender(KEY)
    for i in range(N):
        packet = bytearray(harness.probe(good, 20 + i))
        packet[-14] ^= 0x01 if packet[-14] ^ 0x01 not in MAGIC else 0x03  # CRC byte
        harness.deliver(bytes(packet))
    unknown = bytearray(harness.probe(Sender(None), 1))
    unknown[7:10] = bytes([0x11, 0x22, 0x03])  # msgid 0x032211: in no dialect
    for _ in range(N):
        harness.deliver(bytes(unknown))
    flagged = bytearray(
        Sender(None).clean(lambda: mavlink2.MAVLink_heartbeat_message(1, 0, 0, 0, 0, 3))
    )
    flagged[2] |= 0x02
    for _ in range(N):
        harness.deliver(bytes(flagged))
    for i in range(N):
        harness.deliver(harness.probe(Sender(None), 30 + i))  # unsigned
    for i in range(N):
        harness.deliver(harness.probe(Sender(WRONG_KEY), 40 + i))  # wrong key
    replayed = harness.probe(good, 50)
    assert harness.probe_handled(good, 51)
    harness.deliver(replayed)  # older timestamp than the packet already accepted
    counters = harness.counters()
    assert counters.bad_crc == N
    assert counters.unknown_msgid == N
    assert counters.bad_flags == N
    assert counters.unsigned == N
    assert counters.bad_signature == N + 1
    if harness.datagram:
        half = harness.probe(good, 60)[:12]
        for _ in range(N):
            harness.deliver(half)
        assert harness.counters().truncated == N
    else:
        harness.deliver(harness.probe(good, 60)[:12])  # cut short; the stream continues
    assert harness.probe_handled(good, 61)
    assert not harness.handled(20) and not harness.handled(30) and not harness.handled(40)


def test_signing_key_sources(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    raw = bytes(range(32))
    (tmp_path / "hex.key").write_text(raw.hex() + "\n")
    assert load_signing_key(tmp_path / "hex.key") == raw
    (tmp_path / "phrase.key").write_text("  correct horse  ")
    assert load_signing_key(tmp_path / "phrase.key") == hashlib.sha256(b"correct horse").digest()
    monkeypatch.setenv("TEST_MAV_KEY", raw.hex().upper())
    assert load_signing_key(env_var="TEST_MAV_KEY") == raw
    monkeypatch.delenv("TEST_MAV_KEY")
    with pytest.raises(LinkConfigurationError, match="TEST_MAV_KEY"):
        load_signing_key(env_var="TEST_MAV_KEY")
    (tmp_path / "empty.key").write_text("\n")
    with pytest.raises(LinkConfigurationError, match="empty"):
        load_signing_key(tmp_path / "empty.key")
    with pytest.raises(LinkConfigurationError, match="missing"):
        load_signing_key(tmp_path / "missing.key")
    with pytest.raises(LinkConfigurationError):
        SigningConfig(b"short")
