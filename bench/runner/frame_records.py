"""The CAN frames of a run as its log writer and recording processes receive them.

The run hands its frames over in chunks (``bench.runner.can_logs``), each a list of items:

* ``(channel, bytes)``: consecutive classic data frames of one ``channel`` (``None`` for the
  bench's own frames, the bus's name for those a ``zenoh`` bus received) packed with
  :data:`PACKED_FRAME` (lane index, time stamp, arbitration id, flags: 1 extended,
  2 received; DLC; data zero-padded to 8 bytes), 23 bytes a frame; nearly all of the traffic;
* ``(lane_index, can.Message)``: any other frame (error, remote or FD frames, a DLC that is
  not the data's length), as it is.

Packing a frame takes about a third of the time that pickling the tuple of its fields did
(the loop's slack pays for it), and the order of the frames is kept across both kinds.
"""

from __future__ import annotations

import struct
from collections.abc import Iterable, Iterator, Sequence
from typing import Any, Final

import can

PACKED_FRAME: Final = struct.Struct("<BdIBB8s")
"""A classic data frame: lane index, timestamp, arbitration id, flags, DLC, data."""
_EXTENDED: Final = 1
_RECEIVED: Final = 2

RecordItem = tuple[Any, bytes] | tuple[int, can.Message]
"""One item of a chunk (module docstring): a channel and packed frames, or one frame."""


class FramePacker:
    """Builds one chunk (module docstring) from batches of frames, in order.

    Consecutive packable frames of one channel go into one run however many batches they
    came in (the bench's own frames, nearly all of them, make one run a chunk): a chunk is
    then a few long byte strings, cheap to pickle and to unpickle.
    """

    def __init__(self) -> None:
        self._items: list[RecordItem] = []
        self._run = bytearray()
        self._run_channel: Any = None
        self.frames = 0
        """Frames added since the last :meth:`take`."""

    def add(self, lane: int, frames: Sequence[can.Message]) -> None:
        """Append ``frames`` of the bus with index ``lane``, in order."""
        pack = PACKED_FRAME.pack
        run, run_channel, items = self._run, self._run_channel, self._items
        for frame in frames:
            data = frame.data
            dlc = frame.dlc
            if dlc == len(data) and not (
                frame.is_error_frame or frame.is_remote_frame or frame.is_fd
            ):
                channel = frame.channel
                if channel != run_channel:
                    if run:
                        items.append((run_channel, bytes(run)))
                        run.clear()
                    run_channel = channel
                flags = _EXTENDED if frame.is_extended_id else 0
                if frame.is_rx:
                    flags |= _RECEIVED
                run += pack(lane, frame.timestamp, frame.arbitration_id, flags, dlc, data)
                continue
            if run:
                items.append((run_channel, bytes(run)))
                run.clear()
            items.append((lane, frame))
        self._run_channel = run_channel
        self.frames += len(frames)

    def take(self) -> list[RecordItem]:
        """The chunk of every frame added since the last call (empty if none)."""
        items = self._items
        if self._run:
            items.append((self._run_channel, bytes(self._run)))
            self._run.clear()
        self._items = []
        self.frames = 0
        return items


def frame_fields(
    items: Iterable[RecordItem],
) -> Iterator[tuple[int, float, int, bool, int, bytes, can.Message | None]]:
    """Each frame of a chunk as ``(lane_index, timestamp, arbitration_id, is_rx, dlc, data,
    message)``; ``message`` is the frame itself for the frames that were not packed."""
    for first, second in items:
        if isinstance(second, bytes):
            for lane, timestamp, arbitration_id, flags, dlc, data in PACKED_FRAME.iter_unpack(
                second
            ):
                is_rx = bool(flags & _RECEIVED)
                yield lane, timestamp, arbitration_id, is_rx, dlc, data[:dlc], None
        else:
            yield (
                first,
                second.timestamp,
                second.arbitration_id,
                second.is_rx,
                second.dlc,
                bytes(second.data),
                second,
            )


def frame_messages(items: Iterable[RecordItem]) -> Iterator[tuple[int, can.Message]]:
    """Each frame of a chunk as ``(lane_index, can.Message)``, as it was sent or received."""
    for first, second in items:
        if isinstance(second, bytes):
            for lane, timestamp, arbitration_id, flags, dlc, data in PACKED_FRAME.iter_unpack(
                second
            ):
                message = can.Message(
                    timestamp=timestamp,
                    arbitration_id=arbitration_id,
                    is_extended_id=bool(flags & _EXTENDED),
                    is_rx=bool(flags & _RECEIVED),
                    dlc=dlc,
                    data=data[:dlc],
                    channel=first,
                    check=False,
                )
                yield lane, message
        else:
            yield first, second
