"""The run's helpers (the zenoh monitor's session; the MCAP recording, CAN log writer and
no-SAS shadow processes), started on a thread of their own while the run's own thread warms
up.

Starting a process blocks the thread that starts it until the child has begun the new
program, and on this shared 2-core machine that wait was 0.4-55 ms a process, at random (the
child waits for a CPU). In a thread of its own the waits overlap the warm-up instead of
adding to the time before the first cycle; the thread takes the helpers' side of the CPU
split, so the processes it starts, and zenoh's threads, keep off the loop's CPU. Opening the
monitor's zenoh session took 8-15 ms of the run's own thread before it moved here.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from contextlib import AbstractContextManager, ExitStack

from bench.recording import RunFolder
from bench.recording.mcap_process import RecordingProcess
from bench.run_description import RunDescription
from bench.runner.can_logs import CanLogProcess
from bench.runner.mcap_recording import start_recording
from bench.runner.shadow_process import ShadowProcess
from links.zenoh.monitor import MonitorPublisher

ShadowStart = Callable[[], ShadowProcess | None]
MonitorStart = Callable[[], MonitorPublisher]


class RunHelpers:
    """The helpers of one run; :meth:`close` ends them, shadow first, the recording after the
    CAN log writer (it gets the CAN logs' last frames), the monitor last."""

    def __init__(
        self,
        recording: RecordingProcess | None,
        can_logs: CanLogProcess | None,
        shadow: ShadowProcess | None,
        closing: ExitStack,
        monitor: MonitorPublisher | None = None,
    ) -> None:
        self.recording = recording
        self.can_logs = can_logs
        self.shadow = shadow
        self.monitor = monitor
        self._closing = closing

    def close(self) -> None:
        """Close every helper (each even if another fails; the first failure is raised)."""
        self._closing.close()


def start_helpers(
    description: RunDescription,
    folder: RunFolder,
    *,
    mcap: bool | None,
    foxglove_port: int | None,
    shadow: ShadowStart,
    monitor: MonitorStart | None = None,
) -> RunHelpers:
    """Start the run's helpers: the monitor ``monitor()`` opens (first: an address in use
    stops the start before any process), the recording process (when it records MCAP or
    serves Foxglove), the CAN log writer (when there are logs to write or a recording to feed)
    and the shadow ``shadow()`` gives. If one fails to start, those started are closed first."""
    scenario = description.scenario
    with ExitStack() as closing:
        publisher = None if monitor is None else monitor()
        if publisher is not None:
            closing.callback(publisher.close)
        recording = start_recording(
            description, folder.path, mcap=mcap, foxglove_port=foxglove_port
        )
        if recording is not None:
            closing.callback(recording.close)  # after the CAN logs: it gets their last frames
        can_logs = None  # no CAN log and no recording to feed: no writer process (campaigns)
        if scenario.can.log_formats or recording is not None:
            can_logs = CanLogProcess(
                {
                    lane: [folder.can_log_path(lane, fmt) for fmt in scenario.can.log_formats]
                    for lane in description.lanes
                },
                tee=None if recording is None else recording.can_chunk,
            )
            closing.callback(can_logs.close)
        started = shadow()
        if started is not None:
            closing.callback(started.close)
        return RunHelpers(recording, can_logs, started, closing.pop_all(), publisher)


class HelperStart:
    """:func:`start_helpers` run on a thread of its own, inside ``side()`` (the helpers' CPUs).

    :meth:`result` waits for it and returns the helpers, or raises what stopped their start;
    :meth:`close` (for an exit stack) waits too and closes whatever was started.
    """

    def __init__(
        self,
        start: Callable[[], RunHelpers],
        side: Callable[[], AbstractContextManager[None]],
    ) -> None:
        self._helpers: RunHelpers | None = None
        self._error: BaseException | None = None
        self._thread = threading.Thread(
            target=self._start, args=(start, side), name="hilbench-helper-start"
        )
        self._thread.start()

    def _start(
        self, start: Callable[[], RunHelpers], side: Callable[[], AbstractContextManager[None]]
    ) -> None:
        try:
            with side():
                self._helpers = start()
        except BaseException as error:  # handed to the run's thread by result()
            self._error = error

    def result(self) -> RunHelpers:
        """The started helpers (waiting for their start); the start's error if it failed."""
        self._thread.join()
        if self._error is not None:
            raise self._error
        assert self._helpers is not None
        return self._helpers

    def close(self) -> None:
        """Wait for the start and close whatever it started (nothing if it failed)."""
        self._thread.join()
        if self._helpers is not None:
            self._helpers.close()
