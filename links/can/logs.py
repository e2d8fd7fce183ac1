"""Per-bus CAN recordings in python-can formats (candump ``.log``, Vector ``.asc``/``.blf``).

The files read back with ``can.LogReader``, ``python -m can.player``, ``python -m can.logplayer``
style tools and cantools (``cantools decode``/``plot`` with the generated DBC).
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from pathlib import Path
from types import TracebackType
from typing import TextIO

import can
from can.util import channel2int

from links.errors import LinkClosedError, LinkConfigurationError

LOG_FORMATS = ("log", "asc", "blf")
"""File suffixes a recorder can write: candump text, Vector ASCII, Vector binary."""


def _plain_channel(message: can.Message) -> tuple[bool, str | int | None]:
    """Whether ``message`` takes the writers' fast path (a classic data frame whose channel is
    a plain name or number), and that channel."""
    channel = message.channel
    if message.is_error_frame or message.is_remote_frame or message.is_fd:
        return False, None
    if channel is None or isinstance(channel, str | int):
        return True, channel
    return False, None


class CandumpLogWriter(can.CanutilsLogWriter):
    """``can.CanutilsLogWriter`` with a fast path for classic data frames; same lines.

    The bench logs every frame of every lane bus; the base writer rebuilds the channel name
    and the line piece by piece for each one. Other frames go to the base writer.
    """

    def __init__(
        self, file: str | Path | TextIO, channel: str = "vcan0", append: bool = False
    ) -> None:
        super().__init__(file, channel=channel, append=append)
        self._names: dict[str | int | None, str] = {}

    def on_message_received(self, msg: can.Message) -> None:
        first = self.last_timestamp
        plain, channel = _plain_channel(msg)
        if first is None or not plain:
            super().on_message_received(msg)
            return
        timestamp = msg.timestamp
        if timestamp is None or timestamp < first:
            timestamp = first
        name = self._names.get(channel)
        if name is None:
            given = channel if channel is not None else self.channel
            name = f"can{given}" if isinstance(given, int) or given.isdigit() else given
            self._names[channel] = name
        arbitration_id = (
            f"{msg.arbitration_id:08X}" if msg.is_extended_id else f"{msg.arbitration_id:03X}"
        )
        direction = "R" if msg.is_rx else "T"
        self.file.write(
            f"({timestamp:f}) {name} {arbitration_id}#{msg.data.hex().upper()} {direction}\n"
        )


class VectorAscWriter(can.ASCWriter):
    """``can.ASCWriter`` with a fast path for classic data frames; same lines.

    The header and the first frame (which starts the trigger block) go through the base
    writer, as do error, remote and CAN FD frames.
    """

    def __init__(self, file: str | Path | TextIO, channel: int = 1) -> None:
        super().__init__(file, channel=channel)
        self._numbers: dict[str | int | None, int] = {}

    def on_message_received(self, msg: can.Message) -> None:
        plain, channel = _plain_channel(msg)
        if not self.header_written or not plain:
            super().on_message_received(msg)
            return
        number = self._numbers.get(channel)
        if number is None:
            converted = channel2int(channel)
            number = self.channel if converted is None else converted + 1
            self._numbers[channel] = number
        arbitration_id = (
            f"{msg.arbitration_id:X}x" if msg.is_extended_id else f"{msg.arbitration_id:X}"
        )
        direction = "Rx" if msg.is_rx else "Tx"
        timestamp = msg.timestamp
        if timestamp is None:
            timestamp = self.last_timestamp
        if timestamp >= self.started:
            timestamp -= self.started
        data = msg.data.hex(" ").upper()
        self.file.write(
            f"{timestamp: 9.6f} {number}  {arbitration_id:<15} {direction:<4} d {msg.dlc:x} "
            f"{data}\n"
        )


def log_writer(path: Path | str, channel: str | None = None) -> can.Listener:
    """A writer for ``path`` chosen by its suffix, the fast ones for ``.log`` and ``.asc``.

    ``channel`` names the bus in ``.log`` lines for frames without a channel of their own.
    """
    suffix = Path(path).suffix
    if suffix == ".log":
        return CandumpLogWriter(path) if channel is None else CandumpLogWriter(path, channel)
    if suffix == ".asc":
        return VectorAscWriter(path)
    writer: can.Listener = can.Logger(path)
    return writer


def _writer(path: Path, suffix: str, bus_name: str) -> can.Listener:
    if suffix == "blf":
        return can.BLFWriter(path)
    return log_writer(path, bus_name if suffix == "log" else None)


class BusLogRecorder:
    """Writes every frame given to :meth:`record` to ``<folder>/<bus_name>.<format>`` files."""

    def __init__(
        self, folder: Path | str, bus_name: str, formats: Iterable[str] = ("log", "asc")
    ) -> None:
        chosen = tuple(formats)
        unknown = [f for f in chosen if f not in LOG_FORMATS]
        if unknown or not chosen:
            raise LinkConfigurationError(
                f"CAN log formats {chosen!r}: choose from {', '.join(LOG_FORMATS)}"
            )
        self.bus_name = bus_name
        self.paths = tuple(Path(folder) / f"{bus_name}.{suffix}" for suffix in chosen)
        self._closed = False
        self._writers: list[can.Listener] = []
        try:
            for path, suffix in zip(self.paths, chosen, strict=True):
                path.parent.mkdir(parents=True, exist_ok=True)
                self._writers.append(_writer(path, suffix, bus_name))
        except OSError as error:
            self.close()
            raise LinkConfigurationError(f"cannot create CAN log {path}: {error}") from error

    def record(self, message: can.Message) -> None:
        """Append one frame (sent or received) to every file."""
        if self._closed:
            raise LinkClosedError(f"CAN log of {self.bus_name} is closed")
        for writer in self._writers:
            writer.on_message_received(message)

    def close(self) -> None:
        """Flush and close the files; later calls do nothing."""
        if self._closed:
            return
        self._closed = True
        for writer in self._writers:
            writer.stop()

    def __enter__(self) -> BusLogRecorder:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()


def read_log(path: Path | str) -> Iterator[can.Message]:
    """The frames of a recorded file in order (any format ``can.LogReader`` knows)."""
    with can.LogReader(path) as reader:
        yield from reader
