"""Monitor publisher and subscriber: cross-process delivery, status queryable, rate limits."""

from __future__ import annotations

import json
import subprocess
import textwrap
import time

import numpy as np
import pytest

from links.errors import FrameError, LinkClosedError, LinkConfigurationError
from links.zenoh.monitor import (
    MonitorPublisher,
    MonitorSubscriber,
    decode_payload,
    encode_payload,
    monitor_key,
)
from links.zenoh.session import ZenohEndpoints, close_session, open_session

WAIT_S = 30.0
"""Upper bound of a wait for messages that must come (wait_for returns once they have)."""

SUBSCRIBER_SCRIPT = textwrap.dedent(
    """
    import json, sys, time
    from links.zenoh.monitor import MonitorSubscriber

    endpoint, run = sys.argv[1], sys.argv[2]
    wanted = {"timing", "vote", "events", "transients"}
    with MonitorSubscriber(endpoint, run) as sub:
        print("ready", flush=True)
        deadline = time.monotonic() + 30.0
        while time.monotonic() < deadline:
            if wanted <= {m.topic for m in sub.messages()}:
                break
            time.sleep(0.02)
        out = {
            "messages": [[m.key, m.payload] for m in sub.messages()],
            "status": sub.query_status(),
            "invalid": sub.invalid,
        }
    print(json.dumps(out), flush=True)
    """
)


def test_subscriber_in_another_process_receives_a_run_and_its_status(
    endpoint: str, python: str
) -> None:
    with MonitorPublisher("run1", endpoint) as pub:
        assert pub.role == "hub"
        pub.set_status({"verdict": "running", "sim_time_s": 1.5})
        proc = subprocess.Popen(
            [python, "-c", SUBSCRIBER_SCRIPT, endpoint, "run1"],
            stdout=subprocess.PIPE,
            text=True,
        )
        try:
            assert proc.stdout is not None
            assert proc.stdout.readline().strip() == "ready"
            pub.timing({"lateness_us": {"p50": 12.0, "p99": 80.0, "max": 150.0}, "overruns": 0})
            pub.vote("q_dps", {"A": 1.0, "B": 1.1, "C": 7.0, "voted": 1.1, "spread": 6.0})
            pub.event({"t_s": 3.2, "kind": "lane_failed", "lane": "C", "signal": "q_dps"})
            pub.transient({"t_s": 3.2, "peak_delta_q_dps": 0.4, "within_limits": True})
            stdout, _ = proc.communicate(timeout=60)
        finally:
            proc.kill()
            proc.wait()
    result = json.loads(stdout.strip().splitlines()[-1])
    received = dict((key, payload) for key, payload in result["messages"])
    assert received["hilbench/run1/timing"]["lateness_us"]["p99"] == 80.0
    assert received["hilbench/run1/vote/q_dps"]["voted"] == 1.1
    assert received["hilbench/run1/events"]["lane"] == "C"
    assert received["hilbench/run1/transients"]["within_limits"] is True
    assert result["status"] == {"run1": {"verdict": "running", "sim_time_s": 1.5}}
    assert result["invalid"] == 0


def test_status_queryable_answers_the_latest_status(endpoint: str) -> None:
    with MonitorPublisher("r", endpoint) as pub, MonitorSubscriber(endpoint, "r") as sub:
        assert sub.query_status() == {"r": {}}
        pub.set_status({"verdict": "running"})
        status = {"verdict": "pass", "t": float("inf")}
        pub.set_status(status)
        status["verdict"] = "changed after set"  # the publisher keeps its own copy
        assert sub.query_status() == {"r": {"verdict": "pass", "t": None}}


def test_malformed_samples_are_counted_not_raised(endpoint: str) -> None:
    with MonitorPublisher("r", endpoint) as pub, MonitorSubscriber(endpoint, "*") as sub:
        raw = open_session(ZenohEndpoints.join(endpoint))
        try:
            raw.put("hilbench/r/events", b"{not json")
            raw.put("hilbench/r/timing", b"[1, 2, 3]")
            raw.put("hilbench/r/vote/q_dps", b"\xff\xfe")
            pub.event({"kind": "after garbage"})
            got = sub.wait_for(lambda m: m.payload.get("kind") == "after garbage", WAIT_S)
            # the garbage comes from another session: no ordering against the event, so wait
            deadline = time.monotonic() + WAIT_S
            while sub.invalid < 3 and time.monotonic() < deadline:
                time.sleep(0.01)
        finally:
            close_session(raw)
        assert got is not None
        assert sub.invalid == 3
        assert sub.received == 1


def _values(sub: MonitorSubscriber, key: str) -> list[object]:
    return [m.payload["n"] for m in sub.messages() if m.key == key]


def test_rate_limit_per_key_holds_back_and_flushes_latest_events_never(endpoint: str) -> None:
    now = [0.0]
    pub = MonitorPublisher("r", endpoint, max_rate_hz=10.0, clock=lambda: now[0])
    sub = MonitorSubscriber(endpoint, "r")
    try:
        assert pub.timing({"n": 0}) is True
        now[0] = 0.04
        assert pub.vote("q_dps", {"n": 0}) is True
        now[0] = 0.05
        assert pub.timing({"n": 1}) is False  # within 100 ms of n=0
        assert pub.vote("p_dps", {"n": 0}) is True  # another key, its own budget
        assert all(pub.event({"n": i}) for i in range(5))  # never limited
        now[0] = 0.11
        assert pub.timing({"n": 2}) is True
        now[0] = 0.12
        assert pub.timing({"n": 3}) is False
        assert pub.suppressed == 2
        pub.close()
        pub.close()
        assert sub.wait_for(lambda m: m.topic == "timing" and m.payload["n"] == 3, WAIT_S)
        assert sub.wait_for(lambda m: m.topic == "events" and m.payload["n"] == 4, WAIT_S)
        assert _values(sub, "hilbench/r/timing") == [0, 2, 3]
        assert _values(sub, "hilbench/r/events") == [0, 1, 2, 3, 4]
        with pytest.raises(LinkClosedError):
            pub.timing({"n": 9})
    finally:
        pub.close()
        sub.close()


def test_payload_encoding_handles_numpy_and_non_finite_values() -> None:
    data = encode_payload(
        {"x": float("nan"), "a": np.float32(1.5), "arr": np.arange(3), "k": [1.0, -np.inf]}
    )
    assert decode_payload(data) == {"x": None, "a": 1.5, "arr": [0, 1, 2], "k": [1.0, None]}
    with pytest.raises(FrameError):
        encode_payload({"obj": object()})
    with pytest.raises(FrameError):
        decode_payload(b'"a string"')


@pytest.mark.parametrize(
    ("run", "topic", "name"),
    [
        ("can", "timing", None),
        ("a/b", "timing", None),
        ("r", "bogus", None),
        ("r", "vote", None),
        ("r", "timing", "x"),
        ("r", "lanes", "*"),
    ],
)
def test_bad_keys_are_configuration_errors(run: str, topic: str, name: str | None) -> None:
    with pytest.raises(LinkConfigurationError):
        monitor_key(run, topic, name)


def test_second_publisher_on_the_same_endpoint_joins_the_first(endpoint: str) -> None:
    with (
        MonitorPublisher("bench", endpoint) as hub,
        MonitorPublisher("laneB", endpoint) as member,
        MonitorSubscriber(endpoint) as sub,
    ):
        assert (hub.role, member.role) == ("hub", "member")
        member.lane("B", {"state": "engaged"})
        hub.lane("A", {"state": "engaged"})

        assert sub.wait_for(lambda m: m.name == "B", WAIT_S) is not None
        assert sub.wait_for(lambda m: m.name == "A", WAIT_S) is not None
        assert sorted(sub.query_status()) == ["bench", "laneB"]
