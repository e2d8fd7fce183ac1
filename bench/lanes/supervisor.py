"""Starts, watches, faults and stops the FCC lane processes of one run.

Each lane is ``python -m bench.cli fcc --lane X ...`` (the running interpreter), in its own
process group so that a Ctrl-C at the terminal reaches only the bench, which then stops the
lanes in order. Start-up handshake: every lane prints ``READY <lane>`` on stdout once its
buses and its zenoh session are open; a lane that exits or stays silent past the timeout
raises :class:`LaneStartError` naming it, with the end of its stderr.

No orphans: :meth:`LaneSupervisor.close` (also on ``with`` exit and from the bench's
``finally``) sends SIGTERM, waits, then SIGKILLs and reaps; a crashed or SIGKILLed bench takes
its lanes with it through ``PR_SET_PDEATHSIG`` set in each lane (and each lane's parent-pid
check). A stopped (SIGSTOPped) lane gets SIGCONT before SIGTERM so it can exit.

Fault actions: :meth:`kill` (SIGKILL), :meth:`hang` (SIGSTOP), :meth:`resume` (SIGCONT); a
late start and a slow clock are lane options (``start_delay_s``, ``clock_rate``).
"""

from __future__ import annotations

import os
import select
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import IO

import msgspec

from bench.errors import BenchError

READY_TIMEOUT_S = 30.0
STOP_TIMEOUT_S = 3.0
_STDERR_TAIL = 2000


class LaneStartError(BenchError):
    """A lane process did not report ready (exited, or silent past the timeout)."""


class LaneProcessError(BenchError):
    """A fault action on a lane that has no running process."""


class LaneLaunch(msgspec.Struct, frozen=True):
    """How to start one lane process."""

    lane: str
    clock_rate: float = 1.0
    start_delay_s: float = 0.0


class _Running(msgspec.Struct):
    launch: LaneLaunch
    process: subprocess.Popen[bytes]
    stderr: IO[bytes]
    stderr_path: Path
    stopped: bool = False
    killed: bool = False


class LaneSupervisor:
    """The lane processes of one run (see the module docstring).

    ``scenario`` is the path given to every lane, ``run`` the zenoh run name, ``endpoint`` the
    bench's zenoh hub, ``channel_suffix`` the per-run bus suffix. Lane stderr goes to
    ``log_dir/lane-<X>.stderr`` (a temporary folder if ``log_dir`` is None).
    """

    def __init__(
        self,
        launches: Iterable[LaneLaunch],
        *,
        scenario: str,
        run: str,
        endpoint: str,
        channel_suffix: str = "",
        log_dir: Path | None = None,
        ready_timeout_s: float = READY_TIMEOUT_S,
    ) -> None:
        self.launches = {launch.lane: launch for launch in launches}
        self.scenario = scenario
        self.run = run
        self.endpoint = endpoint
        self.channel_suffix = channel_suffix
        self.ready_timeout_s = ready_timeout_s
        self._tmp: tempfile.TemporaryDirectory[str] | None = None
        if log_dir is None:
            self._tmp = tempfile.TemporaryDirectory(prefix="hilbench-lanes-")
            log_dir = Path(self._tmp.name)
        self.log_dir = log_dir
        self._running: dict[str, _Running] = {}

    def command(self, launch: LaneLaunch) -> list[str]:
        """The command line of one lane process."""
        return [
            sys.executable,
            "-m",
            "bench.cli",
            "fcc",
            "--lane",
            launch.lane,
            "--scenario",
            self.scenario,
            "--run",
            self.run,
            "--zenoh-endpoint",
            self.endpoint,
            f"--channel-suffix={self.channel_suffix}",
            "--clock-rate",
            repr(launch.clock_rate),
            "--start-delay",
            repr(launch.start_delay_s),
        ]

    def start(self) -> None:
        """Start every lane, then wait for each one's ``READY`` (all or none keep running)."""
        try:
            for launch in self.launches.values():
                self._spawn(launch)
            deadline = time.monotonic() + self.ready_timeout_s
            for lane in self.launches:
                self._await_ready(lane, deadline)
        except BaseException:
            self.close()
            raise

    def _spawn(self, launch: LaneLaunch) -> None:
        path = self.log_dir / f"lane-{launch.lane}.stderr"
        stderr = path.open("wb")
        try:
            process = subprocess.Popen(
                self.command(launch),
                stdin=subprocess.DEVNULL,
                stdout=subprocess.PIPE,
                stderr=stderr,
                process_group=0,
            )
        except BaseException:
            stderr.close()
            raise
        self._running[launch.lane] = _Running(launch, process, stderr, path)

    def _await_ready(self, lane: str, deadline: float) -> None:
        running = self._running[lane]
        stdout = running.process.stdout
        assert stdout is not None
        expected = f"READY {lane}".encode()
        buffered = b""
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise LaneStartError(self._start_failure(lane, "no READY before the timeout"))
            readable, _, _ = select.select([stdout], [], [], min(remaining, 0.2))
            if readable:
                chunk = os.read(stdout.fileno(), 4096)
                if not chunk:
                    running.process.wait(STOP_TIMEOUT_S)
                    code = running.process.returncode
                    raise LaneStartError(self._start_failure(lane, f"exited with code {code}"))
                buffered += chunk
                if expected in buffered.splitlines():
                    return

    def _start_failure(self, lane: str, what: str) -> str:
        running = self._running[lane]
        running.stderr.flush()
        tail = running.stderr_path.read_bytes()[-_STDERR_TAIL:].decode(errors="replace")
        return (
            f"FCC lane {lane} process (pid {running.process.pid}) did not start: {what}; "
            f"command: {' '.join(self.command(running.launch))}; stderr:\n{tail.strip()}"
        )

    @property
    def lanes(self) -> tuple[str, ...]:
        """The supervised lanes, in launch order."""
        return tuple(self.launches)

    def pids(self) -> dict[str, int]:
        """Process id of every lane started so far."""
        return {lane: running.process.pid for lane, running in self._running.items()}

    def alive(self, lane: str) -> bool:
        """True while ``lane``'s process exists and has not exited (a stopped one is alive)."""
        running = self._running.get(lane)
        return running is not None and running.process.poll() is None

    def stopped(self, lane: str) -> bool:
        """True while ``lane`` is SIGSTOPped by :meth:`hang`."""
        running = self._running.get(lane)
        return running is not None and running.stopped

    def returncodes(self) -> dict[str, int | None]:
        """Exit code of every lane (None while running; -9 for a SIGKILLed one)."""
        return {lane: running.process.poll() for lane, running in self._running.items()}

    def _signal(self, lane: str, sig: signal.Signals) -> _Running:
        running = self._running.get(lane)
        if running is None or running.process.poll() is not None:
            raise LaneProcessError(f"FCC lane {lane} has no running process to send {sig.name}")
        running.process.send_signal(sig)
        return running

    def kill(self, lane: str) -> None:
        """SIGKILL the lane (a crash): it sends nothing from now on."""
        running = self._signal(lane, signal.SIGKILL)
        running.killed = True
        running.process.wait(STOP_TIMEOUT_S)

    def hang(self, lane: str) -> None:
        """SIGSTOP the lane (a hang): alive but silent until :meth:`resume`."""
        self._signal(lane, signal.SIGSTOP).stopped = True

    def resume(self, lane: str) -> None:
        """SIGCONT a hung lane: it resumes at its current deadline (missed cycles skipped)."""
        self._signal(lane, signal.SIGCONT).stopped = False

    def close(self) -> None:
        """Stop every lane (SIGCONT, SIGTERM, wait, SIGKILL) and reap it; twice is harmless."""
        for running in self._running.values():
            process = running.process
            if process.poll() is None:
                if running.stopped:
                    process.send_signal(signal.SIGCONT)
                process.send_signal(signal.SIGTERM)
        deadline = time.monotonic() + STOP_TIMEOUT_S
        for running in self._running.values():
            process = running.process
            try:
                process.wait(max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
            if process.stdout is not None:
                process.stdout.close()
            running.stderr.close()
        if self._tmp is not None:
            self._tmp.cleanup()
            self._tmp = None

    def stderr_text(self, lane: str) -> str:
        """Everything ``lane`` wrote on stderr so far."""
        running = self._running[lane]
        running.stderr.flush()
        return running.stderr_path.read_text(errors="replace")

    def __enter__(self) -> LaneSupervisor:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()


def launches_for(
    lanes: Iterable[str],
    clock_rates: Mapping[str, float] | None = None,
    start_delays: Mapping[str, float] | None = None,
) -> list[LaneLaunch]:
    """One :class:`LaneLaunch` per lane with its slow-clock rate and late-start delay."""
    rates = clock_rates or {}
    delays = start_delays or {}
    return [LaneLaunch(lane, rates.get(lane, 1.0), delays.get(lane, 0.0)) for lane in lanes]
