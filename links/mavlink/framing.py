"""Resynchronising MAVLink packet parser with per-reason rejection counters.

pymavlink's own stream parser consumes a whole candidate frame when its CRC fails or its
message ID is unknown, so one stray start byte in garbage can swallow the valid packet behind
it. This parser frames candidates itself, decodes them with pymavlink's ``MAVLink.decode`` (so
signing checks are pymavlink's), and on a bad frame steps one byte forward, or straight to a
complete CRC-valid frame found inside the bad one. Nothing it is fed can raise.
"""

from __future__ import annotations

import hashlib
from typing import Any

import msgspec

from links.mavlink.dialect import MavMessage, mavlink2

_MAGIC_V1 = 0xFE
_MAGIC_V2 = 0xFD
_IFLAG_SIGNED = 0x01
_SIGNATURE_LEN = 13


class ParserCounters(msgspec.Struct):
    """What the parser accepted and why it refused the rest (counts, not bytes, except garbage)."""

    packets: int = 0
    garbage_bytes: int = 0
    bad_crc: int = 0
    bad_flags: int = 0
    unknown_msgid: int = 0
    unsigned: int = 0
    bad_signature: int = 0
    truncated: int = 0
    undecodable: int = 0


def _frame_length(buf: bytearray, start: int) -> int | None:
    """Total frame length of the candidate at ``start``, or None while its header is incomplete."""
    if len(buf) - start < 3:
        return None
    magic, payload_len, incompat = buf[start], buf[start + 1], buf[start + 2]
    if magic == _MAGIC_V1:
        return 6 + payload_len + 2
    signed = _SIGNATURE_LEN if incompat & _IFLAG_SIGNED else 0
    return 10 + payload_len + 2 + signed


def _msgid(frame: bytes | bytearray) -> int:
    if frame[0] == _MAGIC_V1:
        return frame[5]
    return frame[7] | (frame[8] << 8) | (frame[9] << 16)


def _crc_ok(frame: bytes | bytearray) -> bool:
    """True when ``frame`` is a known message whose checksum matches (signature not checked)."""
    msgid = _msgid(frame)
    msgtype = mavlink2.mavlink_map.get(msgid)
    if msgtype is None:
        return False
    sig_len = _SIGNATURE_LEN if frame[0] == _MAGIC_V2 and frame[2] & _IFLAG_SIGNED else 0
    end = len(frame) - sig_len
    crc = mavlink2.x25crc(bytes(frame[1 : end - 2]) + bytes([msgtype.crc_extra])).crc
    return bool(crc == (frame[end - 2] | (frame[end - 1] << 8)))


class PacketParser:
    """Turns a byte stream (or a series of datagrams) into decoded messages, counting rejects."""

    def __init__(self, mav: Any) -> None:
        self._mav = mav
        self._buf = bytearray()
        self.counters = ParserCounters()

    def feed(self, data: bytes) -> list[MavMessage]:
        """Add stream bytes; return every message completed by them."""
        self._buf.extend(data)
        return self._drain()

    def feed_datagram(self, data: bytes) -> list[MavMessage]:
        """Parse one datagram on its own: a frame cut off at its end is counted as truncated."""
        messages = self.feed(data)
        if self._buf:
            self.counters.truncated += 1
            self._buf.clear()
        return messages

    def _later_valid_start(self, first: int, end: int) -> int | None:
        """Start of the first complete, CRC-valid frame beginning in ``[first, end)``."""
        buf = self._buf
        pos = first
        while pos < end:
            v2 = buf.find(_MAGIC_V2, pos, end)
            v1 = buf.find(_MAGIC_V1, pos, end)
            hits = [h for h in (v1, v2) if h >= 0]
            if not hits:
                return None
            pos = min(hits)
            length = _frame_length(buf, pos)
            if length is not None and pos + length <= len(buf) and _crc_ok(buf[pos : pos + length]):
                return pos
            pos += 1
        return None

    def _skip(self, count: int) -> None:
        self.counters.garbage_bytes += count
        del self._buf[:count]

    def _drain(self) -> list[MavMessage]:
        out: list[MavMessage] = []
        buf = self._buf
        while buf:
            if buf[0] not in (_MAGIC_V1, _MAGIC_V2):
                starts = [h for h in (buf.find(_MAGIC_V1), buf.find(_MAGIC_V2)) if h >= 0]
                self._skip(min(starts) if starts else len(buf))
                continue
            length = _frame_length(buf, 0)
            if length is None or len(buf) < length:
                later = self._later_valid_start(1, len(buf))
                if later is None:
                    break
                self._skip(later)
                continue
            frame = bytes(buf[:length])
            if frame[0] == _MAGIC_V2 and frame[2] & ~_IFLAG_SIGNED:
                self.counters.bad_flags += 1
                self._skip(1)
                continue
            if _msgid(frame) not in mavlink2.mavlink_map:
                later = self._later_valid_start(1, length)
                if later is not None:
                    self._skip(later)
                    continue
                self.counters.unknown_msgid += 1
                del buf[:length]
                continue
            if not _crc_ok(frame):
                self.counters.bad_crc += 1
                self._skip(1)
                continue
            del buf[:length]
            message = self._decode(frame)
            if message is not None:
                out.append(message)
        return out

    def _forged(self, frame: bytes) -> bool:
        """True for a signed frame whose signature does not match the key.

        Checked before pymavlink sees the frame: pymavlink records a stream's timestamp before it
        compares the signature, so a forged packet with a future timestamp would otherwise make
        every genuine packet after it look like a replay.
        """
        key = self._mav.signing.secret_key
        if key is None or frame[0] != _MAGIC_V2 or not frame[2] & _IFLAG_SIGNED:
            return False
        return hashlib.sha256(key + frame[:-6]).digest()[:6] != frame[-6:]

    def _decode(self, frame: bytes) -> MavMessage | None:
        """Decode a CRC-valid frame; signature refusals and other decode errors are counted."""
        if self._forged(frame):
            self.counters.bad_signature += 1
            return None
        try:
            message = self._mav.decode(bytearray(frame))
        except mavlink2.MAVError as exc:
            if "signature" in exc.message.lower():
                signed = frame[0] == _MAGIC_V2 and frame[2] & _IFLAG_SIGNED
                if signed:
                    self.counters.bad_signature += 1
                else:
                    self.counters.unsigned += 1
            else:
                self.counters.undecodable += 1
            return None
        self.counters.packets += 1
        return message
