"""Cross-process: 10 000 frames over udp_multicast inside a throw-away network namespace."""

from __future__ import annotations

import json
import subprocess
import sys
import uuid
from collections.abc import Iterator
from contextlib import ExitStack
from pathlib import Path

import pytest

from bench.netns import NetnsUnavailableError, multicast_namespace

PEER = Path(__file__).with_name("can_udp_peer.py")
SAMPLES = 1000  # x 10 AHRS frames = 10 000 frames


@pytest.fixture
def netns() -> Iterator[str]:
    """A fresh network namespace with multicast on lo (``bench.netns``); deleted afterwards."""
    with ExitStack() as stack:
        try:
            name = stack.enter_context(multicast_namespace(f"hb-{uuid.uuid4().hex[:8]}"))
        except NetnsUnavailableError as error:
            pytest.skip(str(error))
        yield name


@pytest.mark.netns
def test_sender_and_receiver_processes_exchange_10000_frames(netns: str) -> None:
    prefix = ["ip", "netns", "exec", netns, sys.executable, str(PEER)]
    receiver = subprocess.Popen(
        [*prefix, "receive"],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert receiver.stdout is not None
        port = json.loads(receiver.stdout.readline())["port"]
        sender = subprocess.run(
            [*prefix, "send", str(port), str(SAMPLES)],
            capture_output=True,
            text=True,
            timeout=60,
            check=False,
        )
        assert sender.returncode == 0, sender.stderr
        sent = json.loads(sender.stdout)
        out, err = receiver.communicate("sender done\n", timeout=60)  # it drains, reports
        assert receiver.returncode == 0, err
    finally:
        if receiver.poll() is None:
            receiver.kill()
            receiver.wait()
    report = json.loads(out)
    counters = report["counters"]
    assert sent["sent"] == SAMPLES * 10
    assert report["received"] > 0
    # only losses may happen on this wire, and every received frame is accounted for
    assert {k: v for k, v in counters.items() if k != "code_gap" and v} == {}
    assert report["accepted"] + counters["code_gap"] == report["received"]
    tail = sum(
        (sent["last_codes"][can_id] - code) % 256 if code is not None else SAMPLES
        for can_id, code in report["last_codes"].items()
    )
    lost = report["lost_frames"] + tail
    assert report["received"] + lost == sent["sent"]
    print(
        f"udp_multicast: {report['received']} of {sent['sent']} frames received, {lost} lost "
        f"(detected from rolling codes: {report['lost_frames']} in gaps, {tail} at the end)"
    )
