"""The raw four-process baseline of the across-process latency row: every lane answers every
sample, inside a namespace of its own; outside one it refuses to run."""

from __future__ import annotations

import pytest

from bench.benchmarks import multicast_exchange, multicast_pingpong
from bench.benchmarks.latency import multicast_frame_exchanges
from bench.netns import NetnsUnavailableError, NotInNamespaceError

COUNT = 40


@pytest.mark.netns
def test_each_lane_process_answers_every_sample_over_udp_multicast() -> None:
    try:
        times = multicast_frame_exchanges(COUNT)
    except NetnsUnavailableError as error:
        if "no ip netns" in str(error):
            pytest.skip(str(error))
        raise
    assert sorted(times) == ["A", "B", "C"]
    for lane_times in times.values():
        assert len(lane_times) == COUNT
        assert all(t > 0.0 for t in lane_times)


def test_exchange_refuses_to_run_outside_a_test_namespace(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert multicast_exchange.main(["5"]) == 2
    assert "network namespace" in capsys.readouterr().err
    with pytest.raises(NotInNamespaceError):
        multicast_exchange.exchanges(1)  # called directly: no bus is opened either
    with pytest.raises(NotInNamespaceError):
        multicast_pingpong.round_trips(1)
