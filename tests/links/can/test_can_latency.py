"""Latency tracing: send stamps keyed by seq % 256, commands matched by their service code."""

from __future__ import annotations

import math
import random

import pytest
from can_values import random_command, random_sample

from links.can.canaerospace import LaneEncoder
from links.can.idmap import IdMap
from links.can.integrity import LaneReceiver
from links.can.latency import LatencyTracker


def test_fcc_echoes_the_sample_code_and_the_bench_measures_latency(id_map: IdMap) -> None:
    """Bench clock and FCC clock differ by 1000 s; latency comes out on the bench clock only."""
    rng = random.Random(31)
    tracker = LatencyTracker()
    bench_tx = LaneEncoder(id_map, "B")
    fcc_rx = LaneReceiver(id_map, "B")
    fcc_tx = LaneEncoder(id_map, "B")
    bench_rx = LaneReceiver(id_map, "B", latency=tracker)
    delays = [0.001 + 0.004 * rng.random() for _ in range(600)]
    for seq, delay in enumerate(delays):
        t_bench = seq * 0.005
        tracker.note_sample_sent("B", seq, t_bench)
        for frame in bench_tx.encode_ahrs(random_sample(rng, "B", seq)):
            fcc_rx.feed(frame, 1000.0 + t_bench)
        sample = fcc_rx.latest_ahrs(1000.0 + t_bench)
        assert sample is not None
        command = random_command(rng, "B", source_seq=sample.seq)
        for frame in fcc_tx.encode_command(command):
            bench_rx.feed(frame, t_bench + delay)
    stats = tracker.stats("B")
    assert stats.n == 600
    assert stats.max_s == pytest.approx(max(delays))
    assert stats.p50_s == pytest.approx(sorted(delays)[299], abs=0.0001)
    assert stats.p99_s <= stats.max_s
    assert stats.unmatched == stats.duplicates == 0


def test_unknown_duplicate_and_too_old_commands_are_not_counted() -> None:
    tracker = LatencyTracker(max_latency_s=0.5)
    assert tracker.note_command_received("A", 7, 1.0) is None
    tracker.note_sample_sent("A", 263, 1.0)  # 263 % 256 == 7
    assert tracker.note_command_received("A", 7, 1.01) == pytest.approx(0.01)
    assert tracker.note_command_received("A", 7, 1.02) is None
    tracker.note_sample_sent("A", 8, 2.0)
    assert tracker.note_command_received("A", 8, 2.6) is None
    stats = tracker.stats("A")
    assert (stats.n, stats.unmatched, stats.duplicates) == (1, 2, 1)
    assert math.isnan(tracker.stats("C").p50_s)


def test_application_is_counted_apart_from_arrival_once_per_sample() -> None:
    tracker = LatencyTracker()
    tracker.note_sample_sent("A", 300, 10.0)
    assert tracker.note_command_received("A", 300 % 256, 10.001) == pytest.approx(0.001)
    assert tracker.note_command_applied("A", 300, 10.004) == pytest.approx(0.004)
    assert tracker.note_command_applied("A", 300, 10.009) is None  # the same command, reused
    assert tracker.note_command_applied("A", 301, 10.009) is None  # never sent
    applied = tracker.stats("A", applied=True)
    assert (applied.n, applied.duplicates, applied.unmatched) == (1, 1, 1)
    assert applied.p50_s == pytest.approx(0.004)
    assert tracker.latencies("A") == [pytest.approx(0.001)]
    assert tracker.latencies("A", applied=True) == [pytest.approx(0.004)]
    tracker.note_sample_sent("A", 556, 20.0)  # the slot of 300 again, a new sample
    assert tracker.note_command_applied("A", 556, 20.002) == pytest.approx(0.002)


def test_a_long_run_keeps_its_latencies_in_eight_bytes_each() -> None:
    """A triplex run counts 1 200 latencies a second; kept as Python floats in a list they
    took 32 bytes each (2.3 MB a minute of growth), as doubles 8."""
    import tracemalloc

    tracker = LatencyTracker()
    tracker.note_sample_sent("A", 0, 0.0)  # the lane's ring exists before the count starts
    count = 20_000
    tracemalloc.start()
    try:
        before, _ = tracemalloc.get_traced_memory()
        for seq in range(1, count + 1):
            t_s = seq * 0.005
            tracker.note_sample_sent("A", seq, t_s)
            tracker.note_command_received("A", seq % 256, t_s + 0.001 + (seq % 7) * 1e-4)
        grown, _ = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert tracker.stats("A").n == count
    assert grown - before < 12 * count  # 8 bytes a latency and the array's spare room
    assert tracker.stats("A").p50_s == pytest.approx(0.0013, abs=1e-12)  # 1 ms + 3 x 0.1 ms
