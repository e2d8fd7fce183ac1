"""A run folder written through the recorder reads back exactly: signals, events, summary."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from recording_data import recording_columns, synthetic_rows

from bench.recording import (
    EVENT_KEYS,
    REQUIRED_SUMMARY_KEYS,
    PercentileStats,
    RecorderClosedError,
    RunFolder,
    RunRecorder,
    SignalSchemaError,
    histogram,
    read_events,
    read_signals,
    read_summary,
)
from bench.recording.signals import format_row


def _summary(events: list[dict[str, Any]]) -> dict[str, Any]:
    latency = np.array([120.0, 180.0, 150.0, np.nan, 400.0])
    return {
        "verdict": "pass",
        "scenario": "synthetic",
        "mode": "lockstep",
        "sim_time_s": np.float64(2.0),
        "wall_time_s": 0.25,
        "timing": {"lateness_us": PercentileStats.from_samples([]).to_dict(), "overruns": 0},
        "latency_us": {"can_A": PercentileStats.from_samples(latency).to_dict()},
        "latency_hist": {"can_A": histogram(latency, bins=4)},
        "events": events,
        "transients": [
            {
                "t_s": 1.0,
                "event": "lane_failed",
                "peak_delta_surface_deg": 0.4,
                "peak_delta_q_dps": float("nan"),
                "peak_delta_nz_g": 0.02,
                "within_limits": np.bool_(True),
            }
        ],
        "criteria": [{"name": "damping", "value": 0.61, "limit": 0.5, "passed": True}],
    }


def _record(folder: RunFolder, columns: list[str], rows: np.ndarray, chunk_rows: int) -> None:
    with RunRecorder(folder, columns, chunk_rows=chunk_rows) as recorder:
        for index, row in enumerate(rows):
            # Alternate ndarray and list rows: both paths must format identically.
            recorder.append_row(row if index % 2 else row.tolist())
        recorder.event(0.5, "fault_injected", lane="B", signal="q", reason="hardover", deg=10)
        recorder.event(0.52, "lane_failed", lane="B", signal="q", reason="miscompare")
        recorder.event(1.0, "note", count=np.int64(3), level=np.float64(0.5))
        recorder.write_summary(_summary(recorder.events))


def test_signals_events_and_summary_round_trip(tmp_path: Path) -> None:
    columns = recording_columns()
    rows = synthetic_rows(1000, len(columns))
    folder = RunFolder.create("synthetic", out=tmp_path / "run")
    _record(folder, columns, rows, chunk_rows=64)

    table = read_signals(folder.signals_path)
    assert table.columns == tuple(columns)
    assert table.dropped_lines == []
    assert table.data.shape == rows.shape
    # Exact: same bit patterns, NaN included (-0.0 keeps its sign).
    assert np.array_equal(table.data.view(np.int64), rows.view(np.int64))
    assert table.voted_groups() == {
        "q_dps": ("q_dps_A", "q_dps_B", "q_dps_C"),
        "theta_deg": ("theta_deg_A", "theta_deg_B", "theta_deg_C"),
    }

    log = read_events(folder.events_path)
    assert log.dropped_lines == []
    assert [event["kind"] for event in log.events] == ["fault_injected", "lane_failed", "note"]
    assert all(list(event)[: len(EVENT_KEYS)] == list(EVENT_KEYS) for event in log.events)
    assert log.events[0]["deg"] == 10
    assert log.events[2] == {
        "t_s": 1.0,
        "kind": "note",
        "lane": None,
        "signal": None,
        "reason": "",
        "count": 3,
        "level": 0.5,
    }

    summary = read_summary(folder.summary_path)
    assert set(REQUIRED_SUMMARY_KEYS) <= set(summary)
    assert summary["events"] == log.events
    assert summary["transients"][0]["peak_delta_q_dps"] is None  # NaN is not strict JSON
    assert summary["transients"][0]["within_limits"] is True
    assert summary["latency_us"]["can_A"]["n"] == 4
    assert summary["latency_us"]["can_A"]["max"] == 400.0
    assert summary["timing"]["lateness_us"] == {"p50": None, "p99": None, "max": None, "n": 0}
    json.loads(folder.summary_path.read_text(), parse_constant=pytest.fail)


def test_identical_runs_give_byte_identical_files(tmp_path: Path) -> None:
    columns = recording_columns()
    rows = synthetic_rows(300, len(columns))
    first = RunFolder.create("synthetic", out=tmp_path / "one")
    second = RunFolder.create("synthetic", out=tmp_path / "two")
    _record(first, columns, rows, chunk_rows=7)
    _record(second, columns, rows, chunk_rows=300)
    for name in ("signals.csv", "events.jsonl", "summary.json"):
        assert (first.path / name).read_bytes() == (second.path / name).read_bytes(), name


def test_rows_reach_the_disk_in_whole_lines_while_open(tmp_path: Path) -> None:
    columns = recording_columns()
    rows = synthetic_rows(25, len(columns))
    folder = RunFolder.create("synthetic", out=tmp_path / "run")
    recorder = RunRecorder(folder, columns, chunk_rows=10)
    try:
        for row in rows[:15]:
            recorder.append_row(row)
        assert read_signals(folder.signals_path).rows == 10  # one chunk out, five buffered
        assert folder.signals_path.read_bytes().endswith(b"\n")
        recorder.flush()
        assert read_signals(folder.signals_path).rows == 15
        recorder.event(0.1, "engaged")
        assert len(read_events(folder.events_path).events) == 1  # events are never buffered
    finally:
        recorder.close()
    assert recorder.closed
    recorder.close()  # harmless
    with pytest.raises(RecorderClosedError):
        recorder.append_row(rows[0])
    with pytest.raises(RecorderClosedError):
        recorder.event(0.2, "late")


def test_schema_errors_name_the_problem(tmp_path: Path) -> None:
    columns = recording_columns()
    folder = RunFolder.create("synthetic", out=tmp_path / "run")
    with pytest.raises(SignalSchemaError, match="eta_cmd_deg"):
        RunRecorder(folder, [name for name in columns if name != "eta_cmd_deg"])
    with pytest.raises(SignalSchemaError, match="first column"):
        RunRecorder(folder, [*columns[1:], columns[0]])
    with pytest.raises(SignalSchemaError, match="duplicate columns: q_dps"):
        RunRecorder(folder, [*columns, "q_dps"])
    with pytest.raises(SignalSchemaError, match="plain identifier"):
        RunRecorder(folder, [*columns, "bad,name"])
    with RunRecorder(folder, columns) as recorder, pytest.raises(SignalSchemaError, match="row"):
        recorder.append_row([0.0] * (len(columns) - 1))
    assert read_signals(folder.signals_path).rows == 0


def test_every_float_is_written_in_text_that_reads_back_to_it() -> None:
    rng = np.random.default_rng(11)
    bits = rng.integers(0, 2**63, size=4000, dtype=np.uint64)
    values = [
        *bits.view(np.float64).tolist(),  # every exponent: subnormals, huge, NaN payloads
        *rng.normal(0.0, 1e-5, 1000).tolist(),  # where repr would write e-05 or e-06
        0.0,
        -0.0,
        1.0,
        1e16,
        5e-324,
        float("inf"),
        float("-inf"),
        float("nan"),
    ]
    for start in range(0, len(values), 37):
        row = values[start : start + 37]
        line = format_row(row)
        assert line.endswith(b"\n") and b"\n" not in line[:-1]
        cells = line[:-1].decode("ascii").split(",")
        assert len(cells) == len(row)
        for cell, value in zip(cells, row, strict=True):
            back = float(cell)
            if value != value:
                assert cell == "nan"
            else:
                assert back == value and np.signbit(back) == np.signbit(value), cell
                assert cell in {"inf", "-inf"} or "inf" not in cell
