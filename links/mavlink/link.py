"""One MAVLink 2 link: a transport, an encoder, the resynchronising parser, signing, recording."""

from __future__ import annotations

import time
from typing import Any

import msgspec

from links.errors import LinkClosedError
from links.mavlink.dialect import MavMessage, new_mavlink
from links.mavlink.framing import PacketParser, ParserCounters
from links.mavlink.signing import SigningConfig, apply_signing
from links.mavlink.tlog import TlogWriter
from links.mavlink.transport import Transport


class LinkIdentity(msgspec.Struct, frozen=True):
    """MAVLink system and component IDs this end sends as."""

    system_id: int = 1
    component_id: int = 1


class MavlinkLink:
    """Sends and receives MAVLink 2 messages over a transport; never raises on bad input.

    Every packet sent and every packet accepted is written to ``tlog`` when one is given
    (the link does not close a tlog it was handed).
    """

    def __init__(
        self,
        transport: Transport,
        identity: LinkIdentity = LinkIdentity(),
        signing: SigningConfig | None = None,
        tlog: TlogWriter | None = None,
    ) -> None:
        self.transport = transport
        self.identity = identity
        self._mav = new_mavlink(self, identity.system_id, identity.component_id)
        if signing is not None:
            apply_signing(self._mav, signing)
        self.signing = signing
        self._parser = PacketParser(self._mav)
        self._tlog = tlog
        self._closed = False
        self.sent = 0

    @property
    def counters(self) -> ParserCounters:
        """Receive-side counters (accepted packets and every kind of refusal)."""
        return self._parser.counters

    @property
    def mav(self) -> Any:
        """The pymavlink ``MAVLink`` object, for ``*_encode`` helpers."""
        return self._mav

    def write(self, data: bytes) -> None:
        """Byte sink for pymavlink's encoder: transport plus tlog."""
        self.transport.write(data)
        self.sent += 1
        if self._tlog is not None:
            self._tlog.write(bytes(data))

    def send(self, message: MavMessage) -> None:
        """Encode (sign when configured) and send one message."""
        if self._closed:
            raise LinkClosedError("MAVLink link is closed")
        self._mav.send(message)

    def receive(self) -> list[MavMessage]:
        """Every message that arrived since the last call, without blocking."""
        if self._closed:
            return []
        messages: list[MavMessage] = []
        for chunk in self.transport.read():
            if self.transport.datagram:
                messages.extend(self._parser.feed_datagram(chunk))
            else:
                messages.extend(self._parser.feed(chunk))
        if self._tlog is not None:
            now = time.time()
            for message in messages:
                self._tlog.write(bytes(message.get_msgbuf()), now)
        return messages

    def close(self) -> None:
        """Close the transport; closing twice is harmless."""
        if not self._closed:
            self._closed = True
            self.transport.close()
