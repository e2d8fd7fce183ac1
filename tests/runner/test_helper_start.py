"""The run's helpers start on a thread of their own: their start overlaps the caller's work,
an error of theirs reaches the caller, and whatever started is closed."""

from __future__ import annotations

import socket
import threading
from collections.abc import Callable, Iterator
from contextlib import ExitStack, contextmanager, nullcontext
from functools import partial
from pathlib import Path

import pytest
from mcap.reader import make_reader

from bench.recording import RunFolder
from bench.recording.errors import RecordingError
from bench.run_description import describe
from bench.runner.helper_start import HelperStart, RunHelpers, start_helpers
from bench.scenario.loader import load_scenario
from links.zenoh.monitor import MonitorPublisher


def _helpers(closed: list[str]) -> RunHelpers:
    closing = ExitStack()
    closing.callback(closed.append, "recording")
    closing.callback(closed.append, "can_logs")
    return RunHelpers(None, None, None, closing)


def test_the_start_runs_on_another_thread_inside_the_side_while_the_caller_goes_on() -> None:
    caller = threading.get_ident()
    release = threading.Event()
    seen: list[tuple[str, int]] = []
    closed: list[str] = []

    @contextmanager
    def side() -> Iterator[None]:
        seen.append(("side", threading.get_ident()))
        yield

    def start() -> RunHelpers:
        seen.append(("start", threading.get_ident()))
        assert release.wait(30.0)  # the caller is not held up by a slow start
        return _helpers(closed)

    starting = HelperStart(start, side)
    release.set()  # reached while the start waits: the caller went on
    helpers = starting.result()
    assert [what for what, _ in seen] == ["side", "start"]
    assert all(thread != caller for _, thread in seen)
    assert closed == []
    starting.close()  # closes what started, last started first
    assert closed == ["can_logs", "recording"]
    assert helpers.recording is None


def test_an_error_of_the_start_is_raised_to_the_caller_and_nothing_is_left_to_close() -> None:
    def start() -> RunHelpers:
        raise RecordingError("could not open run.mcap")

    starting = HelperStart(start, nullcontext)
    with pytest.raises(RecordingError, match=r"run\.mcap"):
        starting.result()
    starting.close()  # harmless


def test_a_helper_that_cannot_start_closes_those_started_before_it(tmp_path: Path) -> None:
    description = describe(load_scenario("triplex_pitch_sas"))
    folder = RunFolder.create(description.scenario.name, out=tmp_path / "run")

    def failing_shadow() -> None:
        raise RecordingError("the shadow could not start")

    with pytest.raises(RecordingError, match="shadow"):
        start_helpers(description, folder, mcap=True, foxglove_port=None, shadow=failing_shadow)
    # the recording and the CAN log writer it started were closed: their files are complete
    with (tmp_path / "run" / "run.mcap").open("rb") as stream:
        assert make_reader(stream).get_summary() is not None  # written at the file's close
    assert len(list((tmp_path / "run").glob("can-*.asc"))) == 3
    for log in (tmp_path / "run").glob("can-*.asc"):
        assert log.read_text().rstrip().endswith("End TriggerBlock")  # the writer stopped


def test_the_monitor_opens_first_on_the_helpers_thread_and_closes_if_a_later_helper_fails(
    tmp_path: Path, free_port: Callable[..., int]
) -> None:
    description = describe(load_scenario("triplex_pitch_sas"))
    folder = RunFolder.create(description.scenario.name, out=tmp_path / "run")
    port = free_port()
    opened: list[tuple[MonitorPublisher, int]] = []

    def monitor() -> MonitorPublisher:
        publisher = MonitorPublisher("helpers", f"tcp/127.0.0.1:{port}")
        opened.append((publisher, threading.get_ident()))
        return publisher

    def failing_shadow() -> None:
        assert opened  # the monitor came first
        raise RecordingError("the shadow could not start")

    start = partial(
        start_helpers,
        description,
        folder,
        mcap=False,
        foxglove_port=None,
        shadow=failing_shadow,
        monitor=monitor,
    )
    starting = HelperStart(start, nullcontext)
    with pytest.raises(RecordingError, match="shadow"):
        starting.result()
    ((publisher, thread),) = opened
    try:
        assert thread != threading.get_ident() and publisher.role == "hub"
        with pytest.raises(ConnectionRefusedError):  # its session closed: nothing listens
            socket.create_connection(("127.0.0.1", port), timeout=5.0).close()
    finally:
        publisher.close()  # harmless when closed already
