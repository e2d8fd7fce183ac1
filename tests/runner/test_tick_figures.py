"""One monitor tick's percentiles are worked out once, for the zenoh monitor and the recording
alike, and are what the timer and the latency tracker give."""

from __future__ import annotations

import pytest

from bench.clock import SimClock
from bench.runner.loop_timing import LoopTimer, TimingStats
from bench.runner.tick_figures import LATENCY_WINDOW, TIMING_WINDOW, TickFigures
from links.can.latency import LatencyTracker


class _CountingTimer(LoopTimer):
    def __init__(self, clock: SimClock) -> None:
        super().__init__(clock, 0.001, 2000, cpu_time=clock.now, work_clock=clock.now)
        self.asked: list[int | None] = []

    def stats(self, last: int | None = None, skip: int = 0) -> TimingStats:
        self.asked.append(last)
        return super().stats(last=last, skip=skip)


def _flown(cycles: int) -> tuple[_CountingTimer, LatencyTracker]:
    clock = SimClock()
    timer = _CountingTimer(clock)
    tracker = LatencyTracker()
    for cycle in range(cycles):
        timer.wait(cycle)
        clock.sleep_until(clock.now() + 0.0001 * (1 + cycle % 7))  # work of varying length
        timer.work_done()
        timer.finish(cycle)
        tracker.note_sample_sent("A", cycle % 256, clock.now())
        clock.sleep_until(clock.now() + 0.0002)
        tracker.note_command_received("A", cycle % 256, clock.now())
        tracker.note_command_applied("A", cycle, clock.now() + 0.0003)
        clock.sleep_until(timer.deadline(cycle + 1))
    return timer, tracker


def test_the_timing_is_computed_once_and_is_the_timers_recent_window() -> None:
    timer, tracker = _flown(1500)
    figures = TickFigures(timer, tracker)
    first = figures.timing()
    assert figures.timing() is first and timer.asked == [TIMING_WINDOW]
    expected = timer.stats(last=TIMING_WINDOW).to_dict()
    assert first == {**expected, "overruns": timer.overruns}
    assert first["execution_us"]["max"] == pytest.approx(700.0)  # the longest work: 0.7 ms


def test_a_lanes_latencies_are_computed_once_from_its_recent_ones() -> None:
    timer, tracker = _flown(300)
    figures = TickFigures(timer, tracker)
    latency = figures.latency("A")
    assert figures.latency("A") is latency
    received = tracker.stats("A", last=LATENCY_WINDOW)
    applied = tracker.stats("A", last=LATENCY_WINDOW, applied=True)
    assert latency["n"] == received.n == LATENCY_WINDOW
    assert latency["p50_us"] == pytest.approx(200.0) == received.p50_s * 1e6
    assert latency["applied_p99_us"] == applied.p99_s * 1e6 == pytest.approx(500.0)
