"""The run's recording process: writes ``run.mcap`` and serves the live Foxglove view.

``python -m bench.recording.mcap_writer`` reads length-prefixed pickled chunks on stdin
(``bench.runner.child_pipe``). The first is a :class:`WriterSetup` as a dict; it answers
``ok <port>`` once the file is open and the Foxglove server (if asked for) listens (port 0
when there is none), or ``error: <why>``. Then come two kinds of chunk, in the run's order:

* a list of CAN records (``bench.runner.frame_records``): the very chunks the run hands to
  its CAN log writer (``bench.runner.can_log_writer``), passed on unchanged;
* ``("items", [...])``: rows of ``signals.csv`` (``("row", values)``), events
  (``("event", record)``), transients (``("transient", record)``), monitor-tick messages
  (``("tick", topic, t_s, payload)``) and the loop's time origin (``("origin", t_s)``: the
  bench clock's time of the first cycle, subtracted from the CAN time stamps).

At end of file (the run closed the pipe, or died) it completes the MCAP file (summary,
indexes, fsync) and stops the server, then exits 0; an error is one line on stderr, exit 1.
A run that died before reading the answer does not stop it (``child_pipe.answer``).
It runs in its own session, so a Ctrl-C meant for the run does not cut the file short, and
at idle priority from its start (``child_pipe.start_helper``), every thread of it, the live
server's too, so it never takes a core from the run's loop.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path
from typing import IO, Any

from bench.recording.errors import RecordingError
from bench.recording.mcap_channels import (
    CanDecoder,
    FrameClock,
    McapLayout,
    Message,
    event_message,
    frame_time_us,
    tick_message,
    transient_message,
)
from bench.recording.mcap_file import McapFile
from bench.recording.mcap_schemas import ChannelSpec
from bench.recording.mcap_setup import WriterSetup
from bench.runner.child_pipe import answer, read_chunk
from bench.runner.frame_records import RecordItem, frame_fields
from links.can.idmap import load_id_map


class LiveServer:
    """The Foxglove WebSocket server (``foxglove-sdk``), its own context and channels."""

    def __init__(self, host: str, port: int, channels: Sequence[ChannelSpec]) -> None:
        import foxglove

        self._context = foxglove.Context()
        self._channels = {
            spec.topic: foxglove.Channel(
                spec.topic,
                schema=foxglove.Schema(
                    name=spec.schema_name, encoding="jsonschema", data=spec.schema_bytes
                ),
                message_encoding="json",
                context=self._context,
            )
            for spec in channels
        }
        try:
            self._server = foxglove.start_server(
                name="hilbench", host=host, port=port, context=self._context
            )
        except (RuntimeError, OSError, ValueError) as error:
            raise RecordingError(f"cannot serve Foxglove on ws://{host}:{port}: {error}") from error

    @property
    def port(self) -> int:
        """The port the server listens on."""
        port: int = self._server.port
        return port

    def log(self, message: Message) -> None:
        """Publish one message to the subscribers of its channel."""
        topic, log_time, data = message
        self._channels[topic].log(data, log_time=log_time)

    def stop(self) -> None:
        """Stop serving."""
        self._server.stop()


class Recording:
    """Where the messages go: the MCAP file and/or the live server."""

    def __init__(self, setup: WriterSetup) -> None:
        layout = McapLayout(setup.lanes, setup.columns)
        self.layout = layout
        self.decoder = CanDecoder(load_id_map(setup.id_map), setup.lanes)
        self.lanes = setup.lanes
        self.clock = FrameClock()
        channels = layout.channels()
        self.file: McapFile | None = None
        self.server: LiveServer | None = None
        try:
            if setup.mcap_path is not None:
                self.file = McapFile(Path(setup.mcap_path), channels, setup.metadata)
            if setup.foxglove is not None:
                self.server = LiveServer(*setup.foxglove, channels)
        except BaseException:
            self.close()
            raise

    def put(self, message: Message) -> None:
        """Write and publish one message."""
        if self.file is not None:
            self.file.write(message)
        if self.server is not None:
            self.server.log(message)

    def frames(self, records: Sequence[RecordItem]) -> None:
        """One chunk of CAN records (``bench.runner.frame_records``)."""
        lanes, decoder, put, clock = self.lanes, self.decoder, self.put, self.clock
        for lane_index, timestamp, arbitration_id, is_rx, dlc, data, _ in frame_fields(records):
            lane = lanes[lane_index]
            when_us = clock.log_time_us(lane, frame_time_us(timestamp))
            put(decoder.message(lane, when_us, arbitration_id, dlc, data, is_rx))

    def items(self, items: Sequence[tuple[Any, ...]]) -> None:
        """One chunk of rows, events, transients and ticks."""
        for item in items:
            kind = item[0]
            if kind == "row":
                for message in self.layout.row_messages(item[1]):
                    self.put(message)
            elif kind == "event":
                self.put(event_message(item[1]))
            elif kind == "transient":
                self.put(transient_message(item[1]))
            elif kind == "tick":
                self.put(tick_message(item[1], item[2], item[3]))
            elif kind == "origin":
                self.clock.origin_us = frame_time_us(item[1])
            else:
                raise ValueError(f"unknown item kind {kind!r}")

    def close(self) -> None:
        """Complete the file, stop the server; closing twice is harmless."""
        try:
            if self.file is not None:
                self.file.close()
        finally:
            if self.server is not None:
                self.server.stop()
                self.server = None


def serve(stdin: IO[bytes], stdout: IO[bytes]) -> None:
    """Open what the first chunk asks for, then record every chunk until end of file."""
    raw = read_chunk(stdin)
    if raw is None:
        return
    try:
        recording = Recording(WriterSetup.from_dict(raw))
    except Exception as error:
        answer(stdout, f"error: {error}")
        raise
    try:
        # the run may be gone already (killed before this answer): record what it handed over
        answer(stdout, f"ok {0 if recording.server is None else recording.server.port}")
        while (chunk := read_chunk(stdin)) is not None:
            if isinstance(chunk, list):
                recording.frames(chunk)
            else:
                recording.items(chunk[1])
    finally:
        recording.close()


def main() -> int:
    """Serve stdin until end of file; 0 when the file was completed."""
    try:
        serve(sys.stdin.buffer, sys.stdout.buffer)
    except Exception as error:  # the run reads this line; the file is closed by then
        print(f"MCAP writer: {type(error).__name__}: {error}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
