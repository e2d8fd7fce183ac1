"""An interrupted run leaves whole lines and every appended row; the summary is never torn."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from recording_data import recording_columns, synthetic_rows

from bench.recording import (
    REQUIRED_SIGNAL_COLUMNS,
    RunFolder,
    RunRecorder,
    SignalSchemaError,
    SummaryError,
    read_events,
    read_signals,
    read_summary,
    write_summary,
)
from bench.recording.linefile import LineFile


class _StopRunError(Exception):
    """Stands in for KeyboardInterrupt without upsetting pytest."""


def _minimal_summary(verdict: str) -> dict[str, Any]:
    return {
        "verdict": verdict,
        "scenario": "synthetic",
        "mode": "realtime",
        "sim_time_s": 1.0,
        "wall_time_s": 1.0,
        "timing": {"lateness_us": {"p50": 1.0, "p99": 2.0, "max": 3.0}, "overruns": 0},
        "latency_us": {},
        "events": [],
        "transients": [],
        "criteria": [],
    }


@pytest.mark.parametrize("stop", [_StopRunError, KeyboardInterrupt])
def test_exception_mid_run_keeps_every_appended_row(
    tmp_path: Path, stop: type[BaseException]
) -> None:
    columns = recording_columns()
    rows = synthetic_rows(500, len(columns))
    stop_at = 337  # not a multiple of the chunk: some rows are still in memory
    folder = RunFolder.create("synthetic", out=tmp_path / "run")
    recorder = RunRecorder(folder, columns, chunk_rows=50)
    with pytest.raises(stop):
        try:
            for index, row in enumerate(rows):
                if index == stop_at:
                    raise stop()
                recorder.append_row(row)
                if index == 100:
                    recorder.event(row[0], "fault_injected", lane="A")
        finally:
            recorder.write_summary(_minimal_summary("interrupted"))
            recorder.close()
    text = folder.signals_path.read_bytes()
    assert text.endswith(b"\n")
    table = read_signals(folder.signals_path)
    assert table.dropped_lines == []
    assert np.array_equal(table.data, rows[:stop_at], equal_nan=True)
    assert [event["kind"] for event in read_events(folder.events_path).events] == ["fault_injected"]
    assert read_summary(folder.summary_path)["verdict"] == "interrupted"


def test_close_cuts_a_partial_line_left_by_an_interrupted_write(tmp_path: Path) -> None:
    path = tmp_path / "lines.txt"
    file = LineFile(path)
    file.write(b"t_s,x\n0.0,1.0\n")
    file.write(b"0.01,2.")  # what a write cut short by a signal can leave
    file.close()
    file.close()
    assert path.read_bytes() == b"t_s,x\n0.0,1.0\n"


def test_reader_drops_a_partial_tail_and_says_so(tmp_path: Path) -> None:
    signals = tmp_path / "signals.csv"
    signals.write_text("t_s,x\n0.0,1.0\n0.01,2.5\n0.02,3")
    table = read_signals(signals)
    assert table.rows == 2
    assert table.dropped_lines == [4]
    assert table.column("x").tolist() == [1.0, 2.5]
    events = tmp_path / "events.jsonl"
    events.write_text('{"t_s": 0.1, "kind": "a"}\nnot json\n{"t_s": 0.3, "kind": "c"}\n{"t_s": 0.4')
    log = read_events(events)
    assert [event["kind"] for event in log.events] == ["a", "c"]
    assert log.dropped_lines == [2, 4]


_CHILD = textwrap.dedent(
    """
    import sys, time
    from pathlib import Path
    from bench.recording import REQUIRED_SIGNAL_COLUMNS, RunFolder, RunRecorder
    folder = RunFolder.create("child", out=Path(sys.argv[1]))
    recorder = RunRecorder(folder, REQUIRED_SIGNAL_COLUMNS, chunk_rows=16)
    row = 0
    try:
        while True:
            recorder.append_row([float(row)] * len(REQUIRED_SIGNAL_COLUMNS))
            row += 1
            if row % 20 == 0:
                recorder.flush()
            time.sleep(0.0005)
    except KeyboardInterrupt:
        print(row, flush=True)
    finally:
        recorder.close()
    """
)


def test_sigint_to_a_recording_process_leaves_a_complete_csv(tmp_path: Path) -> None:
    out = tmp_path / "child-run"
    child = subprocess.Popen(
        [sys.executable, "-c", _CHILD, str(out)], stdout=subprocess.PIPE, text=True
    )
    try:
        signals = out / "signals.csv"
        deadline = time.monotonic() + 20.0
        seen = 0
        while seen < 100 and time.monotonic() < deadline:
            time.sleep(0.05)
            if signals.exists():
                # created a moment ago, its header line may not be written yet
                with contextlib.suppress(SignalSchemaError):
                    seen = read_signals(signals).rows
        assert seen >= 100, "the child never wrote rows"
        child.send_signal(signal.SIGINT)
        stdout, _ = child.communicate(timeout=20.0)
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
    assert child.returncode == 0
    table = read_signals(signals)
    assert table.dropped_lines == []
    assert table.rows >= seen
    # The signal may land inside append_row after the row was buffered: one more row, never less.
    assert int(stdout) <= table.rows <= int(stdout) + 1
    assert table.time.tolist() == [float(row) for row in range(table.rows)]  # no gap, no repeat


def test_failed_summary_write_leaves_the_old_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = tmp_path / "summary.json"
    write_summary(path, _minimal_summary("pass"))
    original = path.read_bytes()

    with pytest.raises(TypeError):
        write_summary(path, {**_minimal_summary("fail"), "extra": object()})
    assert path.read_bytes() == original

    def broken_fsync(descriptor: int) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(os, "fsync", broken_fsync)
    with pytest.raises(OSError, match="disk full"):
        write_summary(path, _minimal_summary("fail"))
    monkeypatch.undo()
    assert path.read_bytes() == original
    assert sorted(os.listdir(tmp_path)) == ["summary.json"]  # no temp file left behind
    assert json.loads(original)["verdict"] == "pass"


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"verdict": "maybe"}, "verdict"),
        ({"timing": {"overruns": 0}}, "lateness_us"),
        ({"events": None}, "events"),
        ({"latency_hist": {"can_A": {"bin_edges_us": [0, 1], "counts": [1, 2]}}}, "can_A"),
        ({"latency_hist": {"can_A": [1, 2]}}, "latency_hist.can_A"),
        ({"latency_hist": [1, 2]}, "latency_hist"),
    ],
)
def test_summary_schema_is_checked(tmp_path: Path, change: dict[str, Any], message: str) -> None:
    with pytest.raises(SummaryError, match=message):
        write_summary(tmp_path / "summary.json", {**_minimal_summary("pass"), **change})
    summary = _minimal_summary("pass")
    del summary["criteria"]
    with pytest.raises(SummaryError, match="criteria"):
        write_summary(tmp_path / "summary.json", summary)
    assert not (tmp_path / "summary.json").exists()


@pytest.mark.parametrize("durable", [True, False])
def test_closing_fsyncs_both_files_unless_the_folder_is_a_throwaway(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, durable: bool
) -> None:
    synced: list[str] = []
    real_fsync = os.fsync

    def fsync(descriptor: int) -> None:
        synced.append(os.readlink(f"/proc/self/fd/{descriptor}"))
        real_fsync(descriptor)

    folder = RunFolder.create("sync", out=tmp_path / "run")
    recorder = RunRecorder(folder, REQUIRED_SIGNAL_COLUMNS, durable=durable)
    recorder.append_row([0.0] * len(REQUIRED_SIGNAL_COLUMNS))
    recorder.event(0.0, "a")
    monkeypatch.setattr(os, "fsync", fsync)
    recorder.close()
    monkeypatch.undo()
    expected = [str(folder.signals_path), str(folder.events_path)] if durable else []
    assert synced == expected
    assert read_signals(folder.signals_path).rows == 1  # complete either way
    assert [event["kind"] for event in read_events(folder.events_path).events] == ["a"]
