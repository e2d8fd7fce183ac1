"""The run's CAN logs are written after the fact: in order, complete, and only as much at a
time as the run loop allows."""

from __future__ import annotations

from contextlib import ExitStack
from pathlib import Path

import can

from bench.recording import RunFolder
from bench.runner.can_logs import DeferredCanLogs, open_lane_logs


def _frame(index: int) -> can.Message:
    return can.Message(
        timestamp=1000.0 + index * 0.001,
        arbitration_id=300 + index % 3,
        is_extended_id=False,
        data=index.to_bytes(8, "big"),
    )


def test_frames_are_held_then_written_in_order_within_the_limits(tmp_path: Path) -> None:
    folder = RunFolder.create("logs", out=tmp_path / "run")
    with ExitStack() as stack:
        logs = DeferredCanLogs(open_lane_logs(stack, folder, ("A", "B"), ("log", "asc")))
        for index in range(40):
            logs.sink("A" if index % 2 == 0 else "B", _frame(index))
        assert logs.backlog == 40
        assert logs.write(limit=5) == 5
        calls = 0

        def three_more() -> bool:
            nonlocal calls
            calls += 1
            return calls <= 3

        assert logs.write(three_more) == 3
        assert logs.backlog == 32
        logs.flush()
        assert logs.backlog == 0
    for lane, first in (("A", 0), ("B", 1)):
        for fmt in ("log", "asc"):
            frames = list(can.LogReader(folder.can_log_path(lane, fmt)))
            assert [int.from_bytes(f.data, "big") for f in frames] == list(range(first, 40, 2))
            assert [f.arbitration_id for f in frames] == [300 + i % 3 for i in range(first, 40, 2)]
