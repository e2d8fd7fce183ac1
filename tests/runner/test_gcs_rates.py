"""A plain pymavlink ground station measures the telemetry rates of the default real-time run,
on an idle host and on a host loaded by CPU burners beside it: what waits for the cycles'
slack (the telemetry) must still get its turn, within 10 % of the configured rates."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import threading
import time
from collections import defaultdict
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest
from pymavlink import mavutil

from bench.runner.run import RunOptions, run_scenario
from bench.scenario.loader import load_scenario
from bench.scenario.model import OverloadAction
from links.mavlink.scheduler import DEFAULT_RATES_HZ

DURATION_S = 8.0
TOLERANCE = 0.10
BURNER_LIFETIME_S = 120
"""A burner ends itself after this long even if the test could not stop it."""


@contextmanager
def _cpu_burners(count: int) -> Iterator[None]:
    """``count`` processes that spin on the CPU (bounded in time), stopped on exit."""
    code = (
        f"import time\nend = time.monotonic() + {BURNER_LIFETIME_S}\n"
        "while time.monotonic() < end: pass"
    )
    burners = [subprocess.Popen([sys.executable, "-c", code]) for _ in range(count)]
    try:
        yield
    finally:
        for burner in burners:
            burner.kill()
            burner.wait()


class _GroundStation:
    """pymavlink on ``udpin``: every message's type and arrival time, from its own thread."""

    def __init__(self, port: int) -> None:
        self._link = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}")
        self.arrivals: defaultdict[str, list[float]] = defaultdict(list)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._listen, daemon=True)
        self._thread.start()

    def _listen(self) -> None:
        while not self._stop.is_set():
            message = self._link.recv_match(blocking=True, timeout=0.2)
            if message is not None:
                self.arrivals[message.get_type()].append(time.monotonic())

    def close(self) -> None:
        self._stop.set()
        self._thread.join(5.0)
        self._link.close()


def _rates(arrivals: dict[str, list[float]]) -> dict[str, float]:
    """Each periodic message's measured rate: (n - 1) over the time from its first to its
    last arrival."""
    return {
        name: (len(times) - 1) / (times[-1] - times[0])
        for name, times in arrivals.items()
        if name in DEFAULT_RATES_HZ and len(times) >= 3
    }


@pytest.mark.realtime
@pytest.mark.parametrize("burners", [0, 2], ids=["idle", "loaded"])
def test_the_ground_station_sees_the_configured_rates(
    tmp_path: Path, free_port: Callable[..., int], burners: int
) -> None:
    port = free_port(socket.SOCK_DGRAM)
    station = _GroundStation(port)
    try:
        with _cpu_burners(burners):
            outcome = run_scenario(
                load_scenario("triplex_pitch_sas"),
                RunOptions(
                    duration_s=DURATION_S,
                    out=tmp_path / "run",
                    report=False,
                    zenoh_endpoint=f"tcp/127.0.0.1:{free_port()}",
                    mavlink_url=f"udpout:127.0.0.1:{port}",
                    # flown to the end however busy: the rates are judged here, not the timing
                    force=True,
                    on_overload=OverloadAction.CONTINUE,
                ),
            )
        time.sleep(0.5)  # the last datagrams on their way
    finally:
        station.close()
    assert outcome.summary["sim_time_s"] == pytest.approx(DURATION_S)
    rates = _rates(station.arrivals)
    assert set(rates) == set(DEFAULT_RATES_HZ), sorted(station.arrivals)
    for name, configured in DEFAULT_RATES_HZ.items():
        assert rates[name] == pytest.approx(configured, rel=TOLERANCE), (
            name,
            rates,
            os.getloadavg(),
        )
