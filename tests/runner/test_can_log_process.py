"""The run's CAN logs, written by a child process: in order, complete, byte for byte what
the writers write in process, only as much at a time as the run loop allows, and never lost
to an interrupt; a writer that cannot write says so."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from collections.abc import Callable
from pathlib import Path

import can
import pytest

from bench.recording.errors import RecordingError
from bench.runner.can_logs import CanLogProcess
from bench.runner.child_pipe import encode_chunk
from bench.runner.frame_records import FramePacker
from bench.runner.run import RunOptions, run_scenario
from bench.scenario.loader import load_scenario
from bench.scenario.model import RunMode
from links.can.logs import log_writer


def _frame(index: int) -> can.Message:
    return can.Message(
        timestamp=1000.0 + index * 0.001,
        arbitration_id=300 + index % 3,
        is_extended_id=False,
        data=index.to_bytes(8, "big"),
    )


def _odd_frames() -> list[can.Message]:
    """Every kind of frame a bus can carry, through the cheap path and the other."""
    return [
        can.Message(timestamp=5.0, arbitration_id=0x12C, data=b"\x01\x02", channel="busA"),
        can.Message(timestamp=5.001, arbitration_id=0x1ABCDEF, is_extended_id=True, is_rx=False),
        can.Message(timestamp=5.002, arbitration_id=0x7FF, is_remote_frame=True, dlc=4),
        can.Message(timestamp=5.003, is_error_frame=True, channel=2),
        can.Message(
            timestamp=5.004,
            arbitration_id=0x100,
            is_fd=True,
            bitrate_switch=True,
            data=bytes(range(12)),
            channel=0,
        ),
        can.Message(timestamp=5.005, arbitration_id=0x101, data=b"\xff" * 8, channel=None),
    ]


def test_frames_are_held_then_handed_over_in_order_within_the_limits(tmp_path: Path) -> None:
    paths = {lane: [tmp_path / f"{lane}.{fmt}" for fmt in ("log", "asc", "blf")] for lane in "AB"}
    logs = CanLogProcess(paths)
    logs.wait_ready()
    for index in range(600):
        logs.sink("A" if index % 2 == 0 else "B", [_frame(index)])
    assert logs.backlog == 600
    assert logs.write(limit=5) == 5
    calls = 0

    def three_more() -> bool:
        nonlocal calls
        calls += 1
        return calls <= 3

    assert logs.write(three_more) == 3
    assert logs.backlog == 592
    logs.close()
    assert logs.backlog == 0
    logs.close()  # twice is harmless
    for lane, first in (("A", 0), ("B", 1)):
        for path in paths[lane]:
            frames = list(can.LogReader(path))
            assert [int.from_bytes(f.data, "big") for f in frames] == list(range(first, 600, 2))
            assert [f.arbitration_id for f in frames] == [300 + i % 3 for i in range(first, 600, 2)]


def test_the_files_are_byte_for_byte_those_of_the_writers_in_process(tmp_path: Path) -> None:
    frames = [*_odd_frames(), *(_frame(i) for i in range(300)), *_odd_frames()]
    logs = CanLogProcess({"A": [tmp_path / "child.log", tmp_path / "child.asc"]})
    logs.wait_ready()
    for frame in frames:
        logs.sink("A", [frame])
    logs.close()
    for suffix in ("log", "asc"):
        writer = log_writer(tmp_path / f"here.{suffix}")
        for frame in frames:
            writer.on_message_received(frame)
        writer.stop()
        here = (tmp_path / f"here.{suffix}").read_text().splitlines()
        child = (tmp_path / f"child.{suffix}").read_text().splitlines()
        if suffix == "asc":  # the first line is the wall-clock date the file was opened
            here, child = here[1:], child[1:]
        assert child == here and len(child) >= len(frames)


def test_a_log_that_cannot_be_opened_is_named(tmp_path: Path) -> None:
    blocked = tmp_path / "not-a-folder"
    blocked.write_text("a file, so nothing can be created under it")
    logs = CanLogProcess({"A": [blocked / "can-A.log"]})
    with pytest.raises(RecordingError, match=r"could not open the CAN logs.*not-a-folder"):
        logs.wait_ready()
    logs.close()


def _wait_gone(pid: int) -> None:
    """Until ``pid`` has exited (it stays a zombie, the test's child, until reaped)."""
    deadline = time.monotonic() + 10.0
    while time.monotonic() < deadline:
        state = Path(f"/proc/{pid}/stat").read_text().split()[2]
        if state == "Z":
            return
        time.sleep(0.01)
    raise AssertionError(f"process {pid} did not exit")


def test_a_writer_that_dies_is_reported_once(tmp_path: Path) -> None:
    logs = CanLogProcess({"A": [tmp_path / "can-A.log"]})
    logs.wait_ready()
    os.kill(logs.writer_pid, signal.SIGKILL)
    _wait_gone(logs.writer_pid)
    for index in range(10):
        logs.sink("A", [_frame(index)])
    with pytest.raises(RecordingError, match=r"CAN log writer stopped while frames were waiting"):
        logs.flush()
    logs.close()  # already reported: no second error


def test_frames_handed_over_survive_the_run_being_killed(tmp_path: Path) -> None:
    path = tmp_path / "can-A.log"
    script = textwrap.dedent(
        f"""
        import os, signal, can
        from bench.runner.can_logs import CanLogProcess
        logs = CanLogProcess({{"A": [{str(path)!r}]}})
        logs.wait_ready()
        for index in range(1000):
            logs.sink("A", [can.Message(timestamp=float(index), arbitration_id=5, data=b"x")])
        logs.flush()
        os.kill(os.getpid(), signal.SIGKILL)
        """
    )
    run = subprocess.run([sys.executable, "-c", script], check=False, timeout=60)
    assert run.returncode == -signal.SIGKILL
    deadline = time.monotonic() + 20.0
    count = 0
    while time.monotonic() < deadline:
        count = len(path.read_text().splitlines()) if path.exists() else 0
        if count == 1000:
            break
        time.sleep(0.05)
    assert count == 1000


def test_a_writer_whose_run_died_before_its_answer_still_writes_its_logs(
    tmp_path: Path, helper_run_gone: Callable[[str, bytes], tuple[int, str]]
) -> None:
    """The run reads the writer's ``ok`` only at a later hand-over, so a run killed early is
    gone before it: the answer's write fails with EPIPE, and the writer must still write and
    close what it was handed (it used to die of the ``BrokenPipeError``, its logs never
    stopped). Here the answer's reader is closed before the writer is handed its logs."""
    path = tmp_path / "can-A.log"
    packer = FramePacker()
    packer.add(0, [_frame(index) for index in range(200)])
    code, said = helper_run_gone(
        "bench.runner.can_log_writer", encode_chunk([[str(path)]]) + encode_chunk(packer.take())
    )
    assert (code, said) == (0, "")
    assert len(path.read_text().splitlines()) == 200


def test_the_writer_runs_at_idle_priority(tmp_path: Path) -> None:
    """It must never take the core from the run's loop (at normal priority, its wake-ups
    made the loop overrun)."""
    logs = CanLogProcess({"A": [tmp_path / "can-A.log"]})
    try:
        # from its start: a fresh interpreter's imports must not compete with the warm-up
        assert os.sched_getscheduler(logs.writer_pid) == os.SCHED_IDLE
        logs.wait_ready()
        assert os.sched_getscheduler(logs.writer_pid) == os.SCHED_IDLE
    finally:
        logs.close()


def test_a_run_whose_can_log_cannot_be_opened_stops_with_the_file_named(tmp_path: Path) -> None:
    """The run does not wait for the writer before its first cycle; the writer's refusal
    still ends the run with a RecordingError naming the file (at a hand-over or at close)."""
    out = tmp_path / "run"
    (out / "can-A.log").mkdir(parents=True)  # a folder where the log file should go
    options = RunOptions(
        mode=RunMode.LOCKSTEP,
        duration_s=1.0,
        out=out,
        overwrite=True,
        report=False,
        zenoh=False,
        mavlink=False,
    )
    with pytest.raises(RecordingError, match=r"could not open the CAN logs.*can-A\.log"):
        run_scenario(load_scenario("triplex_pitch_sas"), options)
