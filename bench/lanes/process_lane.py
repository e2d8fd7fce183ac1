"""One emulated FCC lane as its own process: its buses, its clock, its health on zenoh.

The body of ``hilbench fcc --lane B --scenario S``. The lane opens one python-can bus per
sensor lane of its group (see ``bench.lanes.channels``). Its frame is triggered by its inputs,
as an FCC synchronised to its sensors' data-ready is: it blocks on the buses, feeding every
frame to its own integrity-checking ``LaneReceiver``, until

* every sensor lane of its group has delivered a new sample, or its own sensor lane has and
  the others stayed silent for a grace of a quarter period (a dead sensor does not hold the
  frame up), and at least 0.8 of a period has passed on the lane's own clock since its last
  step (``WallClock``, or ``ScaledClock(rate)`` for the slow-clock fault: a slow lane steps
  slowly whatever the bench sends); when the AHRS reports faster than the lane computes,
  samples that came before that 0.8-period mark do not count (the next one is waited for), or
* 1.5 periods passed without that (the watchdog: the lane steps on what it has, so silent
  sensors are judged stale),

and then

1. steps its ``FccLane`` on the newest valid samples and the pilot controls of its own bus
   (IDs 400-403, normalised by the actuator limits: ``bench.lanes.pilot``),
2. sends the command frames on its own lane's bus; their service code is the message code of
   the lane's own AHRS sample, so the bench measures latency on its clock alone,
3. publishes its health (timing, receiver counters, its ``MonitorReport`` as JSON, its voted
   body rates, its SAS parameters) on
   ``hilbench/<run>/lanes/<lane>.fcc`` (:func:`health_key`).

SAS parameter changes from the bench (``bench.lanes.parameters``) are applied at the start of
the step after they arrive.

Power-up: the lane listens, but votes and monitors nothing until every sensor lane of its
group has delivered a sample (the bench starts sending after the handshake; judging that
silence would isolate every sensor before the run began).

Lateness is from the moment a step was due to its start: from the watchdog, from the 0.8-period
mark, or from the wake-up that found the inputs complete (so it includes draining the frames
that woke the lane: about 20 us a frame on ``udp_multicast``). Periods
missed while the process was stopped or starved are counted as skipped, never caught up in a
burst. ``READY <lane>`` is printed
on stdout once the buses and the zenoh session are open (the supervisor's handshake).
SIGTERM and SIGINT end the loop cleanly; the lane also exits when its parent dies (Linux
``PR_SET_PDEATHSIG``, and a parent-pid check every cycle where that is not available).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import math
import os
import signal
import sys
import time
from collections import deque
from collections.abc import Callable
from types import FrameType
from typing import Any

import can
import msgspec
import numpy as np

from bench.clock import Clock, ScaledClock, WallClock
from bench.errors import FccConfigError, ScenarioError
from bench.fcc.lane import FccLane
from bench.lanes.channels import lane_bus_config
from bench.lanes.parameters import ParameterInbox
from bench.lanes.pilot import surfaces_from_controls
from bench.lanes.report_codec import VOTED_SIGNALS, report_to_dict
from bench.run_description import describe
from bench.scenario.loader import load_scenario
from bench.scenario.model import RunMode
from links.can.bus import open_bus, pending_frames, send_frames
from links.can.canaerospace import LaneEncoder
from links.can.integrity import LaneReceiver
from links.percentiles import p50_p99_max
from links.zenoh.monitor import MonitorPublisher
from links.zenoh.session import DEFAULT_ENDPOINT
from plant.state import AhrsSample, Surfaces

_PR_SET_PDEATHSIG = 1
_TIMING_WINDOW = 1000
"""Lateness percentiles are over the last this many cycles."""
EARLIEST_STEP_PERIODS = 0.8
"""A lane never steps sooner than this many of its own periods after its last step."""
INPUT_GRACE_PERIODS = 0.25
"""How long a lane whose own sensor sample is in waits for the other lanes' samples."""
WATCHDOG_PERIODS = 1.5
"""Periods without new inputs after which a lane steps on what it has."""
MAX_BLOCK_S = 0.001
"""Longest single wait on a bus (wall seconds): stop requests and parent checks stay prompt."""


def health_name(lane: str) -> str:
    """The name chunk of a lane process's health key: ``lanes/<lane>.fcc``."""
    return f"{lane}.fcc"


def health_key(run: str, lane: str) -> str:
    """The full zenoh key of lane ``lane``'s health reports in run ``run``."""
    return f"hilbench/{run}/lanes/{health_name(lane)}"


class LaneProcessOptions(msgspec.Struct, frozen=True):
    """What ``hilbench fcc`` was asked to run."""

    lane: str
    scenario: str
    run: str | None = None
    zenoh_endpoint: str = DEFAULT_ENDPOINT
    channel_suffix: str = ""
    clock_rate: float = 1.0
    start_delay_s: float = 0.0


def die_with_parent(sig: int = signal.SIGTERM) -> bool:
    """Ask Linux to send ``sig`` to this process when its parent dies; False where unsupported."""
    if not sys.platform.startswith("linux"):
        return False
    name = ctypes.util.find_library("c")
    try:
        libc = ctypes.CDLL(name, use_errno=True)
        return int(libc.prctl(_PR_SET_PDEATHSIG, sig, 0, 0, 0)) == 0
    except (OSError, AttributeError):
        return False


class _StopFlag:
    """Set by SIGTERM/SIGINT (handled, so the loop ends and the buses close)."""

    def __init__(self) -> None:
        self.stopped = False
        self.signal: int | None = None

    def __call__(self, signum: int, _frame: FrameType | None) -> None:
        self.stopped = True
        self.signal = signum


class LaneProcess:
    """The lane loop; built from :class:`LaneProcessOptions`, run by :meth:`run`."""

    def __init__(self, options: LaneProcessOptions) -> None:
        self.options = options
        description = describe(load_scenario(options.scenario), mode=RunMode.REALTIME)
        scenario = self.scenario = description.scenario
        self.run_name = options.run or scenario.name
        lanes = description.lanes
        if options.lane not in lanes:
            raise ScenarioError(
                scenario.path,
                "redundancy.architecture",
                f"no lane {options.lane!r} in {scenario.architecture} (lanes: {', '.join(lanes)})",
            )
        self.aircraft = description.aircraft
        self.qbar_pa = description.qbar_pa
        self.period_s = 1.0 / scenario.rates.fcc_hz
        self.sample_period_s = 1.0 / scenario.rates.ahrs_hz
        self.fcc = FccLane(options.lane, description.fcc, self.period_s)
        id_map = description.id_map
        self.encoder = LaneEncoder(id_map, options.lane)
        sensor_lanes = tuple(dict.fromkeys((*self.fcc.group, options.lane)))
        self.receivers = {  # the laws fly on the rates and angles, not on a quaternion
            lane: LaneReceiver(id_map, lane, quaternions=False) for lane in sensor_lanes
        }
        self._bus_configs = {
            lane: lane_bus_config(
                scenario,
                id_map,
                lane,
                suffix=options.channel_suffix,
                zenoh_endpoint=options.zenoh_endpoint,
                cross_process=True,
            )
            for lane in sensor_lanes
        }
        self.buses: dict[str, can.BusABC] = {}
        self.publisher: MonitorPublisher | None = None
        self.inbox: ParameterInbox | None = None
        self.params_applied = 0
        self.params_refused = 0
        self.cycles = 0
        self.skipped = 0
        self.overruns = 0
        self.commands_sent = 0
        self.synchronised = False
        self._slow_fields: dict[str, Any] = {}
        self._lateness: deque[float] = deque(maxlen=_TIMING_WINDOW)
        self._execution: deque[float] = deque(maxlen=_TIMING_WINDOW)
        self._used_seq: dict[str, int] = {}

    def open(self) -> None:
        """Open every bus and the zenoh health publisher (closed again if one fails)."""
        try:
            for lane, config in self._bus_configs.items():
                self.buses[lane] = open_bus(config)
            security = self.scenario.zenoh.security  # the bench's identity, as the bench's
            self.publisher = MonitorPublisher(
                self.run_name, self.options.zenoh_endpoint, rate_hz={"lanes": 0.0}, extra=security
            )
            self.inbox = ParameterInbox(self.options.zenoh_endpoint, self.run_name, security)
        except BaseException:
            self.close()
            raise

    def close(self) -> None:
        """Close the buses, the publisher and the parameter inbox; twice is harmless."""
        if self.publisher is not None:
            self.publisher.close()
        if self.inbox is not None:
            self.inbox.close()
        for bus in self.buses.values():
            bus.shutdown()
        self.buses.clear()

    def run(self, stop: _StopFlag, clock: Clock, parent_pid: int) -> None:
        """The FCC loop until ``stop`` is set or the parent is gone."""
        period = self.period_s
        start = clock.now()
        compute_from = start + self.options.start_delay_s * self.options.clock_rate
        last = start - period
        while not stop.stopped:
            due = self._wait_until_due(clock, last, stop, parent_pid)
            if due is None:
                return
            now = clock.now()
            missed = math.floor((now - last) / period) - 1
            if missed > 0:  # stopped or starved: resume now, no burst
                self.skipped += missed
                self.overruns += 1
            self._lateness.append(max(0.0, now - due) / self.options.clock_rate)
            started = time.thread_time()
            self.step(now, computing=now >= compute_from)
            self._execution.append(time.thread_time() - started)
            last = now

    def _wait_until_due(
        self, clock: Clock, last: float, stop: _StopFlag, parent_pid: int
    ) -> float | None:
        """Feed frames as they arrive until the next step is due (see the module docstring);
        returns the lane time it became due, or None when the loop must end."""
        period = self.period_s
        rate = self.options.clock_rate
        own = self.options.lane
        group = self.fcc.group
        earliest = last + EARLIEST_STEP_PERIODS * period
        watchdog = last + WATCHDOG_PERIODS * period
        # sensors that report faster than the lane computes: a sample that came before the
        # earliest step time is superseded by the next one, which the lane steps on
        rebase_at_earliest = self.sample_period_s < EARLIEST_STEP_PERIODS * period
        own_fresh_at: float | None = None
        while not stop.stopped and os.getppid() == parent_pid:
            now = clock.now()
            if now >= watchdog:
                return watchdog
            if rebase_at_earliest:
                if now < earliest:
                    timeout = min((earliest - now) / rate, MAX_BLOCK_S)
                    self._wait_on(own, timeout, clock)
                    continue
                self._mark_used(now)
                rebase_at_earliest = False
            fresh = self._fresh_lanes(now)
            if own_fresh_at is None and (own in fresh or own not in group):
                own_fresh_at = now
            grace_end = math.inf
            if own_fresh_at is not None:
                grace_end = own_fresh_at + INPUT_GRACE_PERIODS * period
            if len(fresh) == len(group) or now >= grace_end:
                if now < earliest:
                    clock.sleep_until(earliest)
                    return earliest
                return now
            missing = next(lane for lane in group if lane not in fresh)
            self._wait_on(missing, min((min(watchdog, grace_end) - now) / rate, MAX_BLOCK_S), clock)
        return None

    def _wait_on(self, lane: str, timeout_s: float, clock: Clock) -> None:
        """Block on ``lane``'s bus for at most ``timeout_s`` wall seconds; feed what came and
        whatever else that bus holds (the rest of a sample's frames are usually right behind)."""
        bus = self.buses[lane]
        message = bus.recv(max(0.0, timeout_s))
        if message is None:
            return
        self.receivers[lane].feed_batch([message, *pending_frames(bus)], clock.now())

    def _mark_used(self, now: float) -> None:
        """Count the samples at hand as stepped on (only newer ones are fresh)."""
        for lane in self.fcc.group:
            sample = self.receivers[lane].latest_ahrs(now)
            if sample is not None:
                self._used_seq[lane] = sample.seq

    def _drain(self, now: float) -> None:
        """Feed every frame waiting on any bus, without blocking."""
        for lane, bus in self.buses.items():
            self.receivers[lane].feed_batch(pending_frames(bus), now)

    def _fresh_lanes(self, now: float) -> set[str]:
        """The group's sensor lanes with a valid sample the lane has not stepped on yet."""
        fresh: set[str] = set()
        for lane in self.fcc.group:
            sample = self.receivers[lane].latest_ahrs(now)
            if sample is not None and sample.seq != self._used_seq.get(lane):
                fresh.add(lane)
        return fresh

    def step(self, now: float, *, computing: bool = True) -> None:
        """One FCC cycle at lane time ``now`` (see the module docstring)."""
        self._drain(now)
        self._apply_parameters()
        self.cycles += 1
        samples: dict[str, AhrsSample | None] = {
            lane: self.receivers[lane].latest_ahrs(now) for lane in self.fcc.group
        }
        for lane, sample in samples.items():
            if sample is not None:
                self._used_seq[lane] = sample.seq
        if not self.synchronised and all(sample is not None for sample in samples.values()):
            self.synchronised = True
        if not (computing and self.synchronised):
            self._publish(now, None, computing=False)
            return
        controls = self.receivers[self.options.lane].latest_pilot_controls(now)
        pilot = Surfaces() if controls is None else surfaces_from_controls(controls, self.aircraft)
        output = self.fcc.step(samples, pilot, self.qbar_pa, now)
        if output.command is not None:
            send_frames(
                self.buses[self.options.lane], self.encoder.encode_command(output.command, now)
            )
            self.commands_sent += 1
        voted = {signal: output.votes[signal].voted for signal in VOTED_SIGNALS}
        self._publish(now, report_to_dict(output.report), computing=True, voted=voted)

    def _apply_parameters(self) -> None:
        """The SAS parameter changes that arrived, into this lane's laws (refusals counted)."""
        if self.inbox is None:
            return
        for name, value in self.inbox.take():
            try:
                self.fcc.laws.set_gain(name, value)
            except FccConfigError:
                self.params_refused += 1
            else:
                self.params_applied += 1

    def _publish(
        self,
        now: float,
        report: dict[str, Any] | None,
        *,
        computing: bool,
        voted: dict[str, float | None] | None = None,
    ) -> None:
        if self.publisher is None:
            return
        payload: dict[str, Any] = {
            "lane": self.options.lane,
            "pid": os.getpid(),
            "t_s": now,
            "computing": computing,
            "clock_rate": self.options.clock_rate,
            "cycles": self.cycles,
            "skipped": self.skipped,
            "overruns": self.overruns,
            "commands": self.commands_sent,
            "report": report,
            "voted": voted,
        }
        if self.cycles % 20 == 1:  # percentiles and counters refreshed every 20 cycles
            self._slow_fields = {
                "lateness_us": self.lateness_us(),
                "execution_us": self.execution_us(),
                "load_p99": self.execution_us()["p99"] * 1e-6 / self.period_s,
                "rejects": {lane: r.counters() for lane, r in self.receivers.items()},
                "gains": self.fcc.laws.parameters(),
                "params": {
                    "applied": self.params_applied,
                    "refused": self.params_refused,
                    "invalid": 0 if self.inbox is None else self.inbox.invalid,
                },
            }
        payload.update(self._slow_fields)
        self.publisher.lane(health_name(self.options.lane), payload)

    def execution_us(self) -> dict[str, float]:
        """p50, p99 and max CPU time of the recent steps (receive, vote, laws, send,
        health), microseconds: the lane's execution time, whose p99 over its period is its
        load (CPU time, as the bench's own capacity check: with four processes on two cores
        the wall time of a step also counts the moments another process had the core)."""
        if not self._execution:
            return {"p50": math.nan, "p99": math.nan, "max": math.nan}
        p50, p99, peak = p50_p99_max(np.asarray(self._execution) * 1e6)
        return {"p50": p50, "p99": p99, "max": peak}

    def lateness_us(self) -> dict[str, float]:
        """p50, p99 and max lateness of the recent cycles, microseconds of wall time."""
        if not self._lateness:
            return {"p50": math.nan, "p99": math.nan, "max": math.nan}
        p50, p99, peak = p50_p99_max(np.asarray(self._lateness) * 1e6)
        return {"p50": p50, "p99": p99, "max": peak}


def run_lane_process(options: LaneProcessOptions, ready: Callable[[str], None]) -> int:
    """Run one lane until SIGTERM/SIGINT or its parent's death; ``ready`` gets ``READY <lane>``.

    Returns 0 on a clean stop (a signal or the parent gone).
    """
    die_with_parent()
    parent_pid = os.getppid()
    stop = _StopFlag()
    previous = {sig: signal.signal(sig, stop) for sig in (signal.SIGTERM, signal.SIGINT)}
    if not options.clock_rate > 0.0:
        raise ValueError(f"clock rate must be > 0, got {options.clock_rate}")
    # sleep only, no spinning: an FCC period of milliseconds tolerates the OS wake-up jitter
    clock: Clock = (
        WallClock(spin_s=0.0)
        if options.clock_rate == 1.0
        else ScaledClock(options.clock_rate, spin_s=0.0)
    )
    lane = LaneProcess(options)
    try:
        lane.open()
        ready(f"READY {options.lane}")
        lane.run(stop, clock, parent_pid)
    finally:
        lane.close()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return 0
