"""CAN bus load from the stuffed-frame bit-length formula (classic CAN, 11-bit data frames).

A standard data frame with ``n`` data bytes has ``47 + 8n`` bits on the wire without stuffing
(SOF 1, ID 11, RTR 1, IDE 1, r0 1, DLC 4, data 8n, CRC 15, CRC delimiter 1, ACK 2, EOF 7,
intermission 3). Stuffing applies to the ``34 + 8n`` bits from SOF to the end of the CRC and
adds at most ``floor((34 + 8n - 1) / 4)`` bits. For 8 bytes: 111 bits nominal, 135 worst case,
so a 1 Mbit/s bus carries 7 400 to 9 000 such frames per second.
"""

from __future__ import annotations

import logging
import warnings
from collections.abc import Mapping

import msgspec

_FIXED_BITS = 47
_STUFFED_FIXED_BITS = 34
_LOGGER = logging.getLogger(__name__)


class BusLoadWarning(UserWarning):
    """A configured set of frame rates does not fit the bus bitrate."""


def nominal_frame_bits(dlc: int) -> int:
    """Bits of an 11-bit data frame with ``dlc`` bytes, no stuff bits."""
    return _FIXED_BITS + 8 * dlc


def worst_case_frame_bits(dlc: int) -> int:
    """Bits of an 11-bit data frame with ``dlc`` bytes and the most stuff bits possible."""
    return _FIXED_BITS + 8 * dlc + (_STUFFED_FIXED_BITS + 8 * dlc - 1) // 4


class BusLoad(msgspec.Struct, frozen=True):
    """Traffic of one bus: frames and bits per second, load as a fraction of the bitrate."""

    bitrate: int
    frames_per_s: float
    bits_per_s_nominal: float
    bits_per_s_worst: float

    @property
    def load_nominal(self) -> float:
        """Fraction of the bitrate used without stuff bits."""
        return self.bits_per_s_nominal / self.bitrate

    @property
    def load_worst(self) -> float:
        """Fraction of the bitrate used with worst-case stuffing."""
        return self.bits_per_s_worst / self.bitrate

    @property
    def exceeds_bitrate(self) -> bool:
        """True when the worst case does not fit (the nominal case may still fit)."""
        return self.load_worst > 1.0


def estimate_load(
    rates_hz: Mapping[int, float], bitrate: int, dlc: int = 8, *, bus: str = "bus"
) -> BusLoad:
    """Load of sending each ID at its rate; warns (BusLoadWarning and log) if it won't fit."""
    frames = float(sum(rates_hz.values()))
    load = BusLoad(
        bitrate=bitrate,
        frames_per_s=frames,
        bits_per_s_nominal=frames * nominal_frame_bits(dlc),
        bits_per_s_worst=frames * worst_case_frame_bits(dlc),
    )
    if load.exceeds_bitrate:
        message = (
            f"{bus}: {frames:.0f} frames/s need {load.load_nominal:.0%} (nominal) to "
            f"{load.load_worst:.0%} (worst case) of {bitrate} bit/s"
        )
        _LOGGER.warning(message)
        warnings.warn(message, BusLoadWarning, stacklevel=2)
    return load


class BusLoadMeter:
    """Counts the frames seen on one bus and reports the load per measuring interval."""

    def __init__(self, bitrate: int, start_t: float) -> None:
        self._bitrate = bitrate
        self._start = start_t
        self._frames = 0
        self._nominal = 0
        self._worst = 0

    def note_frame(self, dlc: int) -> None:
        """Count one data frame of ``dlc`` bytes."""
        self._frames += 1
        self._nominal += _FIXED_BITS + 8 * dlc
        self._worst += worst_case_frame_bits(dlc)

    def measure(self, now: float) -> BusLoad:
        """Load since the previous measurement (or start) up to ``now``; restarts the count."""
        elapsed = now - self._start
        scale = 1.0 / elapsed if elapsed > 0.0 else 0.0
        load = BusLoad(
            bitrate=self._bitrate,
            frames_per_s=self._frames * scale,
            bits_per_s_nominal=self._nominal * scale,
            bits_per_s_worst=self._worst * scale,
        )
        self._start = now
        self._frames = self._nominal = self._worst = 0
        return load
