"""An interrupted run's ``run.mcap`` is complete and readable: Ctrl-C and SIGTERM stop the
run between two cycles and the file holds exactly the run's rows, events and frames; a run
killed outright still leaves a complete file of what it had handed over."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path

import can
from mcap_helpers import McapContent, free_udp_port, lockstep_run, read_mcap
from recording_data import recording_columns, synthetic_rows

from bench.paths import configs_dir
from bench.recording import read_events, read_signals
from bench.recording.mcap_setup import WriterSetup
from bench.recording.summary import read_summary
from bench.runner.child_pipe import encode_chunk
from links.can.idmap import ID_MAP_FILE_NAME

ROW_TOPICS = ("/truth", "/ahrs/A", "/vote", "/surfaces")


def _assert_matches_the_folder(folder: Path, content: McapContent) -> None:
    """Every row, event and frame the folder's files hold is in the MCAP file, none twice."""
    rows = read_signals(folder / "signals.csv").rows
    assert rows > 0
    for topic in ROW_TOPICS:
        assert len(content.messages[topic]) == rows, topic
    truth_times = [message[0] for message in content.messages["/truth"]]
    assert len(set(truth_times)) == rows
    events = read_events(folder / "events.jsonl").events
    assert [log["event"] for log in content.payloads("/events")] == events
    for lane in ("A", "B", "C"):
        frames = list(can.LogReader(folder / f"can-{lane}.log"))
        assert len(content.messages[f"/can/{lane}"]) == len(frames) > 0, lane


def _ctrl_c_once_rows_are_written(out: Path, rows: int, done: threading.Event) -> None:
    """SIGINT to this process once the run in ``out`` has written about ``rows`` rows."""
    deadline = time.monotonic() + 120.0
    signals = out / "signals.csv"
    while not done.is_set() and time.monotonic() < deadline:
        if signals.exists() and signals.stat().st_size > rows * 200:
            os.kill(os.getpid(), signal.SIGINT)
            return
        time.sleep(0.02)


def test_ctrl_c_leaves_a_complete_mcap_of_the_cycles_done(tmp_path: Path) -> None:
    out = tmp_path / "cut"
    done = threading.Event()
    watcher = threading.Thread(target=_ctrl_c_once_rows_are_written, args=(out, 300, done))
    watcher.start()
    try:
        outcome = lockstep_run(out, duration_s=60.0)
    finally:
        done.set()
        watcher.join()
    assert outcome.summary["verdict"] == "interrupted"
    assert 0.0 < outcome.summary["sim_time_s"] < 60.0
    _assert_matches_the_folder(out, read_mcap(out / "run.mcap"))


def _start_run(out: Path, duration_s: float) -> subprocess.Popen[bytes]:
    """``hilbench run`` of the hardover scenario as a process of its own, in lockstep."""
    return subprocess.Popen(
        [
            sys.executable,
            "-m",
            "bench.cli",
            "run",
            "triplex_gyro_hardover",
            "--lockstep",
            "--duration",
            str(duration_s),
            "--out",
            str(out),
            "--no-zenoh",
            "--no-report",
            "--mavlink-url",
            f"udpout:127.0.0.1:{free_udp_port()}",
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )


def _wait_for_rows(out: Path, process: subprocess.Popen[bytes], rows: int) -> None:
    """Return once the run has written ``rows`` rows (generous deadline)."""
    deadline = time.monotonic() + 120.0
    while time.monotonic() < deadline:
        assert process.poll() is None, "the run ended before it was interrupted"
        signals = out / "signals.csv"
        if signals.exists() and signals.stat().st_size > rows * 200:
            return
        time.sleep(0.05)
    raise AssertionError("the run wrote no rows in time")


def test_sigterm_leaves_a_complete_mcap_of_the_cycles_done(tmp_path: Path) -> None:
    out = tmp_path / "term"
    run = _start_run(out, 600.0)
    try:
        _wait_for_rows(out, run, 300)
        run.send_signal(signal.SIGTERM)
        _, stderr = run.communicate(timeout=120.0)
    finally:
        if run.poll() is None:
            run.kill()
            run.wait()
    assert run.returncode == 1, stderr.decode()
    assert read_summary(out / "summary.json")["verdict"] == "interrupted"
    _assert_matches_the_folder(out, read_mcap(out / "run.mcap"))


def test_a_run_killed_outright_still_leaves_a_complete_readable_mcap(tmp_path: Path) -> None:
    """SIGKILL gives the run no chance to close anything: the recording process sees its
    pipe end and completes the file with what it was handed (summary, indexes, CRCs)."""
    out = tmp_path / "killed"
    run = _start_run(out, 600.0)
    try:
        _wait_for_rows(out, run, 300)
        run.kill()
        run.wait(timeout=60.0)
    finally:
        if run.poll() is None:
            run.kill()
            run.wait()
    deadline = time.monotonic() + 120.0
    content: McapContent | None = None
    while content is None and time.monotonic() < deadline:
        try:
            content = read_mcap(out / "run.mcap")
        except Exception:  # not complete yet: no summary section until the process closes it
            time.sleep(0.1)
    assert content is not None, "run.mcap was never completed"
    assert len(content.messages["/truth"]) >= 100
    # both were handed the same frames in the same order; the kill cut each where it was
    # (the CAN log writer, at idle priority, may be the one behind on a slow host)
    logged = [(f.arbitration_id, bytes(f.data)) for f in can.LogReader(out / "can-A.log")]
    recorded = [(m[3]["id"], bytes.fromhex(m[3]["data"])) for m in content.messages["/can/A"]]
    shorter = min(len(logged), len(recorded))
    assert shorter > 0 and logged[:shorter] == recorded[:shorter]
    assert content.message_count == sum(len(messages) for messages in content.messages.values())


def test_a_recording_process_whose_run_died_before_its_answer_still_completes_the_file(
    tmp_path: Path, helper_run_gone: Callable[[str, bytes], tuple[int, str]]
) -> None:
    """The run does not wait for the recording process's ``ok`` (unless it serves the live
    view), so a run killed early is gone before the answer: its write fails with EPIPE, and
    the process must still record what it was handed and complete the file (it used to die
    of the ``BrokenPipeError``, ``run.mcap`` left at its first 145 bytes). Here the answer's
    reader is closed before the process is handed its setup, so it cannot answer in time."""
    path = tmp_path / "run.mcap"
    columns = recording_columns()
    setup = WriterSetup(
        lanes=("A", "B", "C"),
        columns=tuple(columns),
        id_map=str(configs_dir() / "can" / ID_MAP_FILE_NAME),
        mcap_path=str(path),
        metadata={"source": "test"},
    )
    rows = synthetic_rows(50, len(columns)).tolist()
    event = {"t_s": 0.25, "kind": "fault_injected", "lane": "B", "signal": "q_dps"}
    items = [("origin", 0.0), *(("row", row) for row in rows), ("event", event)]
    code, said = helper_run_gone(
        "bench.recording.mcap_writer",
        encode_chunk(setup.to_dict()) + encode_chunk(("items", items)),
    )
    assert (code, said) == (0, "")
    content = read_mcap(path)
    for topic in ROW_TOPICS:
        assert len(content.messages[topic]) == len(rows), topic
    assert len(content.messages["/events"]) == 1
