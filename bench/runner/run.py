"""Run one scenario: build the rig, drive it in lockstep or real time, record and judge it.

The loop is synchronous and single-threaded. In real time each plant cycle waits for its
absolute deadline (``LoopTimer``); in lockstep the ``SimClock`` jumps there. Ctrl-C and
SIGTERM end a run cleanly: everything recorded so far is flushed and the summary says
``"interrupted"``.

A real-time run is preceded by a warm-up: a throwaway copy of the rig (lanes inline, no CAN
logs, no zenoh, telemetry to a socket of its own, rows to a temporary folder) runs
``WARM_UP_S`` of the scenario in lockstep, so the interpreter has specialised the loop's code
and the libraries have done their first-call work before the first deadline. Without it the
first 10-25 cycles of every real-time run overran. The helpers (the zenoh monitor, the
helper processes) start meanwhile on a thread of their own (``bench.runner.helper_start``);
the run's rig is built after it. Python's garbage collector runs only inside the loops
(``bench.runner.collector``).
"""

from __future__ import annotations

import math
import socket
import sys
import tempfile
import time
from collections import deque
from collections.abc import Callable
from contextlib import ExitStack, nullcontext
from functools import partial
from pathlib import Path
from typing import Any

import msgspec
import numpy as np

from bench.clock import Clock, SimClock, WallClock
from bench.fcc.events import FccEvent
from bench.fcc.transients import ReferenceTrack, TransientReference
from bench.recording import PercentileStats, RunFolder, RunRecorder, histogram
from bench.recording.mcap_process import RecordingProcess
from bench.run_description import RunDescription, describe
from bench.runner.can_logs import CanLogProcess
from bench.runner.capacity import PROBE_S, WARM_UP_SKIP_S, CapacityCheck, CapacityError
from bench.runner.collector import setup_frozen
from bench.runner.comparison import ShadowJob
from bench.runner.cpu_split import CpuSplit
from bench.runner.helper_start import HelperStart, start_helpers
from bench.runner.loop_timing import LoopTimer, TimingStats
from bench.runner.mcap_ticks import record_tick
from bench.runner.process_age import process_age_s
from bench.runner.progress import ProgressLine
from bench.runner.reference_process import ReferenceProcess
from bench.runner.rig import BenchRig
from bench.runner.run_queue import RunQueueReading
from bench.runner.shadow_process import ShadowProcess
from bench.runner.signals import RowSnapshot, SignalRow
from bench.runner.stop_signals import StopRequest, TerminatedError, stop_on_signals
from bench.runner.tick_figures import TIMING_WINDOW, TickFigures
from bench.runner.vehicle import VehicleLink
from bench.runner.verdict import judge
from bench.scenario.model import LaneHosting, OverloadAction, RunMode, Scenario
from links.zenoh.denial_log import DenialLog, access_control_enabled
from links.zenoh.monitor import MonitorPublisher

EXIT_PASS = 0
EXIT_FAIL = 1
WARM_UP_S = 0.15
"""Simulated seconds of the lockstep warm-up before a real-time run (the capacity check
measures the part after ``WARM_UP_SKIP_S``). Its 100 measured cycles give the p99 that 200
or 400 give to within 10 % (the default scenario at 1 kHz, eight warm-ups, 2026-12-18: CPU
p99 147-238 us over cycles 50-149, 152-221 over 50-249, 148-238 over 50-449)."""


class RunOptions(msgspec.Struct, frozen=True):
    """Per-run choices that override the scenario (from the command line or a test)."""

    mode: RunMode | None = None
    duration_s: float | None = None
    seed: int | None = None
    out: Path | None = None
    base_dir: Path = Path("runs")
    overwrite: bool = False
    mavlink_url: str | None = None
    zenoh_endpoint: str | None = None
    zenoh: bool | None = None
    mavlink: bool | None = None
    progress: bool = False
    report: bool = True
    warm_up: bool = True
    force: bool = False
    max_load: float | None = None
    on_overload: OverloadAction | None = None
    fault_replay: bool = False
    """A run with faults measures its transients against itself flown without them (same
    seed): a lockstep run flies that first (``bench.runner.reference_replay``; every campaign
    run), a real-time one has it flown beside it (``bench.runner.reference_process``);
    ``hilbench run --fault-replay``. Off, they are measured from the pre-event state."""
    transient_reference: ReferenceTrack | None = None
    """That no-fault replay when the caller has it already (a campaign's worker keeps it for
    the runs that share it)."""
    mcap: bool | None = None
    """Record ``run.mcap`` (``None``: the scenario's ``[recording] mcap``)."""
    foxglove_port: int | None = None
    """Serve the live Foxglove view on this port (``None``: the scenario's
    ``[links.foxglove]``)."""


class RunOutcome(msgspec.Struct):
    """What a run produced: its summary, folder and exit code."""

    summary: dict[str, Any]
    folder: Path
    exit_code: int


def run_scenario(scenario: Scenario, options: RunOptions = RunOptions()) -> RunOutcome:
    """Run ``scenario`` as ``options`` say; returns the outcome (never raises on interrupt)."""
    description = describe(
        scenario, mode=options.mode, seed=options.seed, lane_endpoint=options.zenoh_endpoint
    )
    mode, seed, hosting = description.mode, description.seed, description.hosting
    duration_s = options.duration_s or scenario.duration_s
    max_load = scenario.timing.max_load if options.max_load is None else options.max_load
    folder = RunFolder.create(
        scenario.name, base_dir=options.base_dir, out=options.out, overwrite=options.overwrite
    )
    with ExitStack() as stack, stop_on_signals() as stop:
        split = (  # lane processes are the loop's peers, not its helpers: not for them
            CpuSplit.choose(scenario.timing.loop_cpu)
            if mode is RunMode.REALTIME
            and scenario.timing.pin_loop
            and hosting is not LaneHosting.PROCESS
            else None
        )
        # the run's own work on the loop's CPU; what it starts (processes, zenoh's threads)
        # on the others, which they keep: a helper loading its libraries must not slow the
        # rig's build and warm-up any more than the cycles
        helpers_side = split.helpers_side if split is not None else nullcontext
        if split is not None:
            stack.enter_context(split.loop_side())
        busy_wait = loop_spins(description, split)
        clock: Clock = (
            SimClock()
            if mode is RunMode.LOCKSTEP
            else WallClock(spin_s=math.inf)
            if busy_wait
            else WallClock()
        )
        denial_log = None  # the hub's access-control refusals, counted from zenoh's log
        if access_control_enabled(scenario.zenoh.security):
            denial_log = stack.enter_context(DenialLog(folder.path / "zenoh.log"))
        with helpers_side():
            reference, replay_stopped = _transient_reference(description, duration_s, options, stop)
            if isinstance(reference, ReferenceProcess):
                stack.callback(reference.close)
        monitor_start = None
        if options.zenoh if options.zenoh is not None else scenario.zenoh.enabled:
            monitor_start = partial(
                MonitorPublisher,
                scenario.name,
                options.zenoh_endpoint or scenario.zenoh.listen[0],
                extra=scenario.zenoh.security,
            )
        # the helpers start on a thread of their own while this one warms up
        starting = HelperStart(
            partial(
                start_helpers,
                description,
                folder,
                mcap=options.mcap,
                foxglove_port=options.foxglove_port,
                shadow=partial(_shadow, description, duration_s),
                monitor=monitor_start,
            ),
            helpers_side,
        )
        stack.callback(starting.close)  # after the rig and the recorder
        verdict_override: str | None = "interrupted" if replay_stopped else None
        warm_up_cycles = 0
        capacity: CapacityCheck | None = None
        if mode is RunMode.REALTIME and options.warm_up and verdict_override is None:
            try:
                warm_up_cycles, warm_stats, measured = _warm_up(description, stop)
            except (KeyboardInterrupt, TerminatedError):
                verdict_override = "interrupted"  # the run's loop does not start
            else:
                if hosting is LaneHosting.INLINE:
                    capacity = CapacityCheck.from_stats(
                        "lockstep warm-up",
                        warm_stats,
                        measured,
                        max_load,
                        forced=options.force,
                        lanes_inline=True,
                    )
                    if not capacity.fits and not options.force:
                        verdict_override = "refused"  # the run's loop does not start
        helpers = starting.result()
        recording, can_logs, shadow = helpers.recording, helpers.can_logs, helpers.shadow
        monitor = helpers.monitor
        sink = None if can_logs is None else can_logs.sink
        with helpers_side() if description.opens_threads else nullcontext():
            rig = BenchRig(
                description,
                clock,
                frame_sink=sink,
                lane_log_dir=folder.path,
                transient_reference=reference,
            )
        stack.callback(rig.close)
        vehicle = None
        if options.mavlink if options.mavlink is not None else scenario.mavlink.enabled:
            url = options.mavlink_url or scenario.mavlink.telemetry_url
            vehicle = VehicleLink(rig, url, folder.tlog_path)
            stack.callback(vehicle.close)
        row = SignalRow(
            rig.lanes,
            with_nosas=shadow is not None,
            collective=rig.description.aircraft.has_collective,
        )
        recorder = RunRecorder(folder, row.columns, mirror=recording)
        stack.callback(recorder.close)
        if recording is not None and recording.setup.foxglove is not None:
            recording.wait_ready()  # where the live view is, and a port in use, said now
            print(f"hilbench: Foxglove live view on {recording.live_url}", file=sys.stderr)
        stack.enter_context(setup_frozen())
        loop = _RunLoop(
            rig,
            clock,
            recorder,
            row,
            duration_s,
            mode,
            vehicle,
            monitor,
            shadow,
            ProgressLine(duration_s) if options.progress else None,
            can_logs,
            stop,
            max_behind_s=(
                scenario.timing.max_behind_s
                if mode is RunMode.REALTIME
                and (options.on_overload or scenario.timing.on_overload) is OverloadAction.STOP
                else None
            ),
            probe=(
                _CapacityProbe(max_load, options.force)
                if mode is RunMode.REALTIME and hosting is not LaneHosting.INLINE
                else None
            ),
            recording=recording,
            cpu_times=mode is RunMode.REALTIME,
        )
        startup_s = process_age_s()
        wall_start, cpu_start = time.monotonic(), time.process_time()
        queue_start = RunQueueReading.now()
        try:
            if verdict_override is None:
                loop.run()
        except (KeyboardInterrupt, TerminatedError):
            verdict_override = "interrupted"
        finally:
            wall_time = time.monotonic() - wall_start
            cpu_time = time.process_time() - cpu_start
            queue_end = RunQueueReading.now()
            loop.finish()
            rig.stop_lanes()  # lane processes exit before the summary records their codes
            summary = _summary(scenario, mode, seed, loop, rig, (wall_time, cpu_time), shadow)
            summary["timing"]["warm_up_cycles"] = warm_up_cycles
            if queue_start is not None and queue_end is not None:
                summary["timing"]["run_queue"] = queue_end.since(queue_start)
            if split is not None:
                summary["timing"]["cpus"] = {"loop": split.loop, "others": sorted(split.others)}
            if mode is RunMode.REALTIME:
                summary["timing"]["busy_wait"] = busy_wait
            summary["startup_s"] = startup_s
            if shadow is not None and shadow.failure is not None:
                summary["comparison_error"] = shadow.failure
            if isinstance(reference, ReferenceProcess) and reference.failure is not None:
                summary["transient_reference_error"] = reference.failure
            if loop.probe is not None and loop.probe.check is not None:
                capacity = loop.probe.check
            if capacity is not None:
                summary["capacity"] = capacity.to_dict()
            if loop.refused:
                verdict_override = "refused"
            if verdict_override is not None:
                summary["verdict"] = verdict_override
            if denial_log is not None:
                summary["zenoh"] = _zenoh_denials(denial_log)
            recorder.write_summary(summary)
            recorder.close()
            if monitor is not None:
                monitor.set_status({"state": "finished", "verdict": summary["verdict"]})
    if summary["verdict"] == "refused":
        assert capacity is not None
        ran = f"stopped after {loop.completed} cycles" if loop.completed else "not started"
        raise CapacityError(
            f"{capacity.refusal(scenario.name)} (run {ran}; {folder.path / 'summary.json'} "
            "has the figures)"
        )
    if options.report:
        from bench.report import build_report

        build_report(folder.path)
    exit_code = EXIT_PASS if summary["verdict"] == "pass" else EXIT_FAIL
    return RunOutcome(summary, folder.path, exit_code)


def _zenoh_denials(log: DenialLog) -> dict[str, Any]:
    """``summary.zenoh``: what the hub's access control refused so far and where it is logged;
    said on standard error too, since a refused write changed nothing."""
    denials = log.denials()
    if denials.refused:
        listed = "; ".join(f"{count} x {what}" for what, count in sorted(denials.refused.items()))
        print(
            f"hilbench: zenoh access control refused {listed} (logged in {log.path})",
            file=sys.stderr,
        )
    return {
        "denied": sum(denials.refused.values()),
        "denied_by": denials.refused,
        "write_denied_keys": list(denials.write_denied_keys),
        "log": log.path.name,
    }


def _transient_reference(
    description: RunDescription, duration_s: float, options: RunOptions, stop: StopRequest
) -> tuple[TransientReference | None, bool]:
    """The run's no-fault reference, when it measures its transients against one, and
    whether a stop request ended the replay (the run then does not start). A lockstep run
    flies it first; a real-time one has it flown beside it (``ReferenceProcess``)."""
    if options.transient_reference is not None:
        return options.transient_reference, False
    if not (options.fault_replay and description.scenario.faults):
        return None, False
    if description.mode is RunMode.REALTIME:
        return ReferenceProcess(description.scenario, description.seed, duration_s), False
    from bench.runner.reference_replay import replay_without_faults

    try:
        return replay_without_faults(description, duration_s, stop), False
    except (KeyboardInterrupt, TerminatedError):
        return None, True


def loop_spins(description: RunDescription, split: CpuSplit | None) -> bool:
    """Whether the real-time loop spins between its cycles (``[timing] busy_wait``, off by
    default): only on a CPU of its own, and only when no bus interface's threads need the
    interpreter's lock, which a spinning loop gives up only every switch interval (5 ms; a
    zenoh CAN frame's callback would wait that long). Measured on the default scenario
    (2 cores, 2026-12-18, two rounds of 8 s): cycle CPU execution p50 139-177 us and p99
    250-290 us spinning, 170-201 and 293-369 sleeping. Beside two CPU-bound processes the
    spinning loop overran 10 314 and 10 427 times in 20 000 cycles, the sleeping one 5 395
    and 6 436 (the scheduler shares a CPU fairly with a loop that never sleeps); beside one,
    857 and 921 against 1 023 and 1 079."""
    return (
        split is not None
        and description.scenario.timing.busy_wait
        and description.mode is RunMode.REALTIME
        and not description.opens_threads
    )


def _shadow(description: RunDescription, duration_s: float) -> ShadowProcess | None:
    """The no-SAS shadow of the run, in its own process, when the scenario compares."""
    scenario = description.scenario
    if not scenario.compare_without_sas:
        return None
    rates = scenario.rates
    record_every = round(rates.plant_hz / rates.record_hz)
    cycles = round(duration_s * rates.plant_hz)
    dt_s = 1.0 / rates.plant_hz
    job = ShadowJob(scenario.aircraft, scenario.inputs, dt_s, record_every, cycles // record_every)
    return ShadowProcess(job)


def _warm_up(description: RunDescription, stop: StopRequest) -> tuple[int, TimingStats, int]:
    """Run a throwaway copy of the rig ``WARM_UP_S`` in lockstep (see the module docstring);
    returns the cycles it ran, the timing of those after ``WARM_UP_SKIP_S`` (execution times on
    the real clocks: the capacity check's figures) and how many those are. A stop request ends
    it as it ends a run."""
    with (
        tempfile.TemporaryDirectory(prefix="hilbench-warm-up-") as tmp,
        ExitStack() as stack,
    ):
        clock = SimClock()
        # in-process only: nothing of the warm-up may reach a real bus or a real FCC
        rig = BenchRig(description.in_process(), clock, lane_log_dir=Path(tmp))
        stack.callback(rig.close)
        scenario = description.scenario
        vehicle = None
        if scenario.mavlink.enabled:
            sink = stack.enter_context(socket.socket(socket.AF_INET, socket.SOCK_DGRAM))
            sink.bind(("127.0.0.1", 0))
            vehicle = VehicleLink(rig, f"udpout:127.0.0.1:{sink.getsockname()[1]}", None)
            stack.callback(vehicle.close)
        row = SignalRow(  # the shadow is not the run's process
            rig.lanes, with_nosas=False, collective=rig.description.aircraft.has_collective
        )
        folder = RunFolder.create(scenario.name, out=Path(tmp) / "run")
        recorder = RunRecorder(folder, row.columns, durable=False)  # thrown away at once
        stack.callback(recorder.close)
        loop = _RunLoop(
            rig,
            clock,
            recorder,
            row,
            WARM_UP_S,
            RunMode.LOCKSTEP,
            vehicle,
            None,
            None,
            None,
            None,
            stop,
        )
        with setup_frozen():  # as the run's loop will be
            loop.run()
        loop.finish()
        skip = min(round(WARM_UP_SKIP_S / rig.schedule.dt_s), loop.completed - 1)
        return loop.completed, loop.timer.stats(skip=skip), loop.completed - skip


_SLACK_MARGIN_S = 0.0002
"""Work done in a cycle's slack (messages, rows, shadow, logs) stops this long before the next
deadline."""
_LOG_BACKLOG = 2000
_LOG_FORCED = 16
"""Beyond ``_LOG_BACKLOG`` frames waiting for the CAN logs, each cycle hands over ``_LOG_FORCED``
of them whatever its slack (about twice what a cycle adds): the backlog shrinks again without
one cycle paying for all of it."""
_ROW_BACKLOG = 100
"""Beyond this many rows of ``signals.csv`` waiting, each cycle writes one whatever its slack."""
_SIDE_BACKLOG = 50
"""Beyond this many telemetry and monitor messages waiting, each cycle sends one whatever its
slack."""


def _always() -> bool:
    """A ``keep_going`` that never stops the work (lockstep, the end of a run)."""
    return True


def _before(clock: Clock, stop_s: float) -> Callable[[], bool]:
    """A ``keep_going`` that stops the work once ``clock`` reaches ``stop_s``."""
    now = clock.now

    def keep_going() -> bool:
        return now() < stop_s

    return keep_going


class _RunLoop:
    """The cycle loop and its per-rate side tasks (record, monitor, telemetry, progress).

    ``cpu_times``: time the cycles on the thread's CPU clock too (real time and the warm-up,
    whose figures the capacity check takes; not a lockstep run).
    """

    def __init__(
        self,
        rig: BenchRig,
        clock: Clock,
        recorder: RunRecorder,
        row: SignalRow,
        duration_s: float,
        mode: RunMode,
        vehicle: VehicleLink | None,
        monitor: MonitorPublisher | None,
        shadow: ShadowProcess | None,
        progress: ProgressLine | None,
        can_logs: CanLogProcess | None = None,
        stop: StopRequest | None = None,
        *,
        max_behind_s: float | None = None,
        probe: _CapacityProbe | None = None,
        recording: RecordingProcess | None = None,
        cpu_times: bool = True,
    ) -> None:
        rates = rig.scenario.rates
        schedule = rig.schedule
        self.rig = rig
        self.clock = clock
        self.recorder = recorder
        self.row = row
        self.mode = mode
        self.vehicle = vehicle
        self.monitor = monitor
        self.shadow = shadow
        self.progress = progress
        self.can_logs = can_logs
        self.stop = stop or StopRequest()
        self.cycles = round(duration_s * rates.plant_hz)
        self.timer = LoopTimer(  # a lockstep run's CPU times would cost for no one (LoopTimer)
            clock, schedule.dt_s, self.cycles, cpu_time=time.thread_time if cpu_times else None
        )
        self.record_every = round(rates.plant_hz / rates.record_hz)
        self.monitor_every = round(rates.plant_hz / rates.monitor_hz)
        self.telemetry_every = round(rates.plant_hz / rates.telemetry_hz)
        self.telemetry_cycle = schedule.quiet_cycle(self.telemetry_every, self.record_every)
        self.poll_every = schedule.fcc_every * max(1, self.telemetry_every // schedule.fcc_every)
        """The ground station is served in the manager's cycle of every FCC frame that starts a
        telemetry period (with the defaults every fourth, 50 times a second), between two FCC
        frames, so a parameter it sets reaches every lane before the same frame. Each poll
        costs 10-15 us even with nothing to read; at every FCC frame that was 1-2 % of the
        bench's CPU, for answers a few milliseconds sooner."""
        self.events: list[dict[str, Any]] = []
        self.transients: list[dict[str, Any]] = []
        self.completed = 0
        self.fault_detection_s: dict[str, float] = {}
        self._side_tasks: deque[Callable[[], None]] = deque()
        self._rows: deque[RowSnapshot] = deque()
        self.max_behind_s = max_behind_s
        self.fell_behind_s: float | None = None
        """How late the cycle was that stopped the run (``[timing] max_behind_s``)."""
        self.probe = probe
        self.refused = False
        """The capacity probe of the run's first second stopped it."""
        self.recording = recording
        if recording is not None:
            recording.origin(self.timer.deadline(0))

    def run(self) -> None:
        """Every cycle of the run, each at its deadline (real time) or at once (lockstep)."""
        rig, timer = self.rig, self.timer
        idle = (
            rig.receive_commands_until
            if self.mode is RunMode.REALTIME and rig.waits_on_commands
            else None
        )
        stop = self.stop
        max_behind_s = math.inf if self.max_behind_s is None else self.max_behind_s
        probe = self.probe
        probe_cycle = -1 if probe is None else round(PROBE_S / rig.schedule.dt_s)
        for k in range(self.cycles):
            lateness = timer.wait(k, idle)
            stop.check()  # a Ctrl-C or SIGTERM stops the run here, between two cycles
            if lateness > max_behind_s:
                self.fell_behind_s = lateness  # behind beyond recovery: the run has failed
                break
            if k == probe_cycle and probe is not None and not probe.judge(self, lateness):
                self.refused = True
                break
            result = rig.cycle(k)
            if result.events:
                self._on_events(result.events)
            for record in result.transients:
                self._on_transient(record.to_dict())
            step = k + 1
            if step % self.record_every == 0:
                self._rows.append(self.row.snapshot(rig, step))
            if self.vehicle is not None:
                now = self.clock.now()
                if k % self.poll_every == rig.schedule.manager_phase:
                    self.vehicle.poll(now)  # the ground station (see ``poll_every``)
                if k % self.telemetry_every == self.telemetry_cycle:
                    self._side_tasks.extend(self.vehicle.due_sends(now))
            if step % self.monitor_every == 0 and (
                self.monitor is not None or self.recording is not None
            ):
                figures = TickFigures(timer, rig.latency)  # for the monitor and the recording
                if self.monitor is not None:
                    self._queue_monitor(self.monitor, figures)
                if self.recording is not None:
                    self._side_tasks.append(partial(record_tick, self.recording, rig, figures))
            timer.work_done()
            if self.progress is not None:
                self.progress.update(result.t_s, rig, self._recent_load)
            self._use_slack(step)
            self.completed = step
            timer.finish(k)

    def _recent_load(self) -> float:
        """p99 load of the recent cycles (the progress line's figure)."""
        return self.timer.stats(last=TIMING_WINDOW).load_p99

    def _use_slack(self, step: int) -> None:
        """Work that may wait, done until shortly before the next deadline (in lockstep the
        clock stands still, so all of it): in an AHRS cycle the FCC side reads the frames
        just sent (else the next lane step does), then the waiting telemetry and monitor
        messages go out, the rows of ``signals.csv`` are built and written (with the no-SAS
        shadow's values as they come), and the CAN log frames are handed to their writer."""
        keep_going = _always  # lockstep: the clock stands still until the next cycle
        if self.mode is RunMode.REALTIME:
            keep_going = _before(self.clock, self.timer.deadline(step) - _SLACK_MARGIN_S)
        if self.rig.schedule.ahrs_due(step - 1):
            self.rig.prefetch_lane_frames(keep_going)  # the AHRS frames of this cycle
        self._force_progress()
        if not self._run_side_tasks(keep_going):
            return
        if not self._write_rows(keep_going):
            return
        if self.can_logs is not None:
            self.can_logs.write(keep_going)
        if self.recording is not None:
            self.recording.write(keep_going)

    def _force_progress(self) -> None:
        """A little of each backlog that has grown too long (a stretch of cycles without
        slack), whatever this cycle's slack: backlogs stay bounded, no cycle stalls."""
        if self.can_logs is not None and self.can_logs.backlog >= _LOG_BACKLOG:
            self.can_logs.write(limit=_LOG_FORCED)
        if len(self._side_tasks) >= _SIDE_BACKLOG:
            self._run_side_tasks(limit=1)
        if len(self._rows) >= _ROW_BACKLOG:
            self._write_rows(limit=1)
        if self.recording is not None and self.recording.backlog >= _SIDE_BACKLOG:
            self.recording.write(force=True)

    def _run_side_tasks(
        self, keep_going: Callable[[], bool] = _always, limit: int | None = None
    ) -> bool:
        """Send the waiting telemetry and monitor messages, in order, while ``keep_going()``
        and at most ``limit`` of them; True when none is left."""
        tasks = self._side_tasks
        done = 0
        while tasks:
            if not keep_going() or done == limit:
                return False
            tasks.popleft()()
            done += 1
        return True

    def _write_rows(
        self,
        keep_going: Callable[[], bool] = _always,
        limit: int | None = None,
        *,
        at_end: bool = False,
    ) -> bool:
        """Build and write the waiting rows, oldest first, while ``keep_going()`` and at most
        ``limit`` of them; True when none is left. A row waits for the no-SAS shadow's values
        of its step; in lockstep and at the end of the run the shadow is waited for, in real
        time never (the shadow runs at idle priority: on a busy host it may lag for a while,
        and its rows wait rather than the cycles)."""
        rows, shadow = self._rows, self.shadow
        wait = at_end or self.mode is RunMode.LOCKSTEP
        done = 0
        while rows:
            if done == limit:
                return False
            snapshot = rows[0]
            nosas = None
            if shadow is not None:
                nosas = shadow.values(snapshot.step // self.record_every - 1, wait=wait)
                if nosas is None:
                    return False
            if not keep_going():
                return False
            self.recorder.append_row(self.row.values(snapshot, nosas))
            rows.popleft()
            done += 1
        return True

    def finish(self) -> None:
        """Write the rows still waiting, close the transient windows still open and the
        progress line."""
        self._run_side_tasks()
        self._write_rows(at_end=True)
        for record in self.rig.transient_meter.finish():
            self._on_transient(record.to_dict())
        if self.progress is not None:
            self.progress.close()

    def _on_events(self, events: list[FccEvent]) -> None:
        for event in events:
            record = self.recorder.event(
                event.t_s,
                event.kind.value,
                lane=event.lane,
                signal=event.signal,
                reason=event.reason,
            )
            self.events.append(record)
            fault_t = self.rig.fault_times.get(event.lane)
            if (
                event.kind.value == "lane_failed"
                and fault_t is not None
                and event.lane not in self.fault_detection_s
            ):
                self.fault_detection_s[event.lane] = event.t_s - fault_t
            if self.monitor is not None:
                self.monitor.event(record)
            if self.vehicle is not None:
                text = f"{event.kind.value} {event.lane} {event.signal}: {event.reason}".strip()
                warning = event.kind.value != "sas_engaged"
                self._side_tasks.append(partial(self.vehicle.event, text, warning))

    def _on_transient(self, record: dict[str, Any]) -> None:
        self.transients.append(record)
        if self.recording is not None:
            self.recording.transient(record)
        if self.monitor is not None:
            self.monitor.transient(record)

    def _queue_monitor(self, monitor: MonitorPublisher, figures: TickFigures) -> None:
        """Queue this monitor tick's messages, to be sent in the cycles' slack.

        A tick's dozen JSON messages and percentiles cost about a millisecond together, more
        than a real-time cycle has to spare; each is built from the rig as it is when it is
        sent, within a few cycles of the tick.
        """
        tasks = self._side_tasks
        tasks.append(partial(self._send_timing, monitor, figures))
        tasks.extend(partial(self._send_latency, lane, monitor, figures) for lane in self.rig.lanes)
        tasks.append(partial(self._send_votes, monitor))
        tasks.append(partial(self._send_lanes, monitor))
        tasks.append(partial(self._send_state, monitor))

    def _send_timing(self, monitor: MonitorPublisher, figures: TickFigures) -> None:
        monitor.timing({**figures.timing(), "t_s": self.rig.state.t_s})

    @staticmethod
    def _send_latency(lane: str, monitor: MonitorPublisher, figures: TickFigures) -> None:
        """The lane's recent latencies to the command received (``p50_us`` ...) and to the
        command applied by the manager (``applied_p50_us`` ...)."""
        monitor.latency(f"can_{lane}", figures.latency(lane))

    def _send_votes(self, monitor: MonitorPublisher) -> None:
        rig = self.rig
        output = next((o for o in rig.lane_outputs.values() if o is not None), None)
        if output is not None:
            for signal_name, result in output.votes.items():
                monitor.vote(signal_name, {**result.to_dict(), "t_s": rig.state.t_s})
            return
        # lanes in processes report only the voted values
        for signal_name, voted in rig.voted_rates().items():
            monitor.vote(signal_name, {"signal": signal_name, "voted": voted, "t_s": rig.state.t_s})

    def _send_lanes(self, monitor: MonitorPublisher) -> None:
        rig = self.rig
        health = rig.manager.lanes.health
        for lane in rig.lanes:
            monitor.lane(
                lane,
                {"lane": lane, "status": health[lane].value, "alive": rig.lane_alive(lane)},
            )
        monitor.set_status(
            {
                "state": "running",
                "t_s": rig.state.t_s,
                "sas": rig.sas_state.value,
                "lanes": {lane: health[lane].value for lane in rig.lanes},
            }
        )

    def _send_state(self, monitor: MonitorPublisher) -> None:
        rig = self.rig
        state = rig.state
        monitor.state(
            {
                "t_s": state.t_s,
                "q_dps": math.degrees(state.q),
                "p_dps": math.degrees(state.p),
                "r_dps": math.degrees(state.r),
                "theta_deg": math.degrees(state.theta),
                "phi_deg": math.degrees(state.phi),
                "nz_g": state.nz_g,
                "eta_deg": math.degrees(rig.surfaces.eta_rad),
                "sas": rig.sas_state.value,
            }
        )


def _summary(
    scenario: Scenario,
    mode: RunMode,
    seed: int,
    loop: _RunLoop,
    rig: BenchRig,
    times_s: tuple[float, float],
    shadow: ShadowProcess | None,
) -> dict[str, Any]:
    wall_time_s, cpu_time_s = times_s
    stats = loop.timer.stats()
    execution_us = loop.timer.execution_us()
    latency: dict[str, Any] = {}
    applied: dict[str, Any] = {}
    histograms: dict[str, Any] = {}
    for lane in rig.lanes:
        values_us = np.asarray(rig.latency.latencies(lane)) * 1e6
        latency[f"can_{lane}"] = PercentileStats.from_samples(values_us).to_dict()
        if values_us.size:
            histograms[f"can_{lane}"] = histogram(values_us)
        applied_us = np.asarray(rig.latency.latencies(lane, applied=True)) * 1e6
        applied[f"can_{lane}"] = PercentileStats.from_samples(applied_us).to_dict()
    sim_time = loop.completed * rig.schedule.dt_s
    measured = judge(scenario, loop, rig, compared=shadow is not None)
    summary: dict[str, Any] = {
        "verdict": measured.verdict,
        "scenario": scenario.name,
        "description": scenario.description,
        "aircraft": scenario.aircraft,
        "architecture": scenario.architecture,
        "mode": mode.value,
        "seed": seed,
        "sim_time_s": sim_time,
        "wall_time_s": wall_time_s,
        "cpu_time_s": cpu_time_s,
        "realtime_ratio": sim_time / wall_time_s if wall_time_s > 0 else None,
        "timing": stats.to_dict(),
        "latency_us": latency,
        "latency_applied_us": applied,
        "latency_hist": histograms,
        "execution_hist": histogram(execution_us) if execution_us.size else {},
        "events": loop.events,
        "transients": loop.transients,
        "detection_time_s": loop.fault_detection_s,
        "lanes": rig.lane_summary(),
        "criteria": measured.criteria,
        "comparison": measured.comparison,
        "can": rig.can_summary(),
        "mavlink": None if loop.vehicle is None else loop.vehicle.link_summary(),
    }
    helicopter = rig.description.fcc.laws.helicopter
    if helicopter is not None:
        from bench.fcc.heli_responses import sas_filter_responses

        summary["filters"] = sas_filter_responses(helicopter, 1.0 / scenario.rates.fcc_hz)
    return summary


class _CapacityProbe:
    """The capacity check of a run whose lanes compute elsewhere: made on the run's first
    ``PROBE_S``, from the bench's own cycles and the lanes' reported step loads."""

    def __init__(self, max_load: float, force: bool) -> None:
        self._max_load = max_load
        self._force = force
        self.check: CapacityCheck | None = None

    def judge(self, loop: _RunLoop, lateness_s: float) -> bool:
        """Measure and judge; False when the run should stop (it does not fit, not forced)."""
        timer = loop.timer
        self.check = CapacityCheck.from_stats(
            f"first {PROBE_S:g} s of the run",
            timer.stats(),
            loop.completed,
            self._max_load,
            forced=self._force,
            lane_loads=loop.rig.lane_loads(),
            behind_periods=lateness_s / timer.period_s,
        )
        return self.check.fits or self._force
