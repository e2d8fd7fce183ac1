"""Pass criteria of a scenario, measured on the finished run.

Damping is measured from the recorded truth response (``signals.csv``) over the free part
after the last pilot input on the damping axis ends, not from the model. The window starts
``[criteria] damping_settle_s`` after the input ends (0.5 s by default, five time constants
of a 0.1 s PCU, so the actuator's own decay does not bias the fit of the aircraft's
oscillation) and lasts ``damping_window_s`` (3 s by default).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import msgspec
import numpy as np

from bench.recording import read_signals
from bench.runner.damping import ModeEstimate, measure_mode
from bench.scenario.model import RunMode, Scenario
from bench.scenario.pilot_inputs import Axis

if TYPE_CHECKING:
    from bench.runner.rig import BenchRig
    from bench.runner.run import _RunLoop

_AXIS_OF_SIGNAL = {"q": Axis.PITCH, "p": Axis.ROLL, "r": Axis.YAW}
_DETECTION_KINDS = ("lane_failed", "passive_failure")
TIMING_CRITERIA = frozenset({"max_overruns", "max_overrun_fraction", "max_lateness_periods"})
"""The criteria on how well the run kept its deadlines (the host's share of a verdict)."""
DEFAULT_MAX_OVERRUN_FRACTION = 0.01
"""A real-time scenario that names no timing criterion may overrun in 1 % of its cycles..."""
DEFAULT_MAX_LATENESS_PERIODS = 10.0
"""...and start no cycle more than 10 periods late: a real-time run that loses real time never
passes."""


class Judgement(msgspec.Struct, frozen=True):
    """The verdict, every criterion with its measured value, and the no-SAS comparison."""

    verdict: str
    criteria: list[dict[str, Any]]
    comparison: dict[str, Any] | None


def _criterion(
    name: str,
    value: float | None,
    limit: float,
    upper: bool,
    why_none: str = "",
    why_failed: str = "",
) -> dict[str, Any]:
    passed = (
        value is not None and math.isfinite(value) and (value <= limit if upper else value >= limit)
    )
    result: dict[str, Any] = {"name": name, "value": value, "limit": limit, "passed": passed}
    if value is None and why_none:
        result["note"] = why_none
    elif not passed and why_failed:
        result["note"] = why_failed
    return result


def damping_window(scenario: Scenario) -> tuple[float, float]:
    """Start and end (s) of the free response the damping criteria are measured over."""
    criteria = scenario.criteria
    start = free_response_start(scenario, criteria.damping_signal) + criteria.damping_settle_s
    return start, start + criteria.damping_window_s


def _why_no_damping(scenario: Scenario, t_end_s: float) -> str:
    start, end = damping_window(scenario)
    if t_end_s < end:
        return (
            f"not measurable: the free response is fitted over {start:g}-{end:g} s and the run "
            f"ended at {t_end_s:g} s (run at least {end:g} s)"
        )
    signal = scenario.criteria.damping_signal
    return f"not measurable: no oscillation in {signal} over {start:g}-{end:g} s"


def free_response_start(scenario: Scenario, signal: str) -> float:
    """When the last pilot input on ``signal``'s axis has ended (0 without inputs there)."""
    axis = _AXIS_OF_SIGNAL[signal]
    ends = [
        pilot.start_s + (pilot.duration_s or 0.0) for pilot in scenario.inputs if pilot.axis is axis
    ]
    return max(ends, default=0.0)


def measured_damping(
    scenario: Scenario, t_s: np.ndarray[Any, Any], response: np.ndarray[Any, Any]
) -> ModeEstimate | None:
    """The damping of ``response`` over the free-response window of the scenario."""
    start, _end = damping_window(scenario)
    return measure_mode(t_s, response, start, scenario.criteria.damping_window_s)


def detection_times(scenario: Scenario, events: list[dict[str, Any]]) -> list[float]:
    """Per scheduled fault: time from injection to the first failure declared after it."""
    times: list[float] = []
    for fault in scenario.faults:
        detected = [
            event["t_s"] - fault.t_s
            for event in events
            if event["kind"] in _DETECTION_KINDS
            and event["t_s"] >= fault.t_s
            and event.get("lane") in (fault.lane, "", None)
        ]
        times.append(min(detected) if detected else math.inf)
    return times


def transient_figure(record: dict[str, Any], figure: str) -> float:
    """A transient's figure as its limits are judged: against the no-fault reference when
    the run had one (``vs_reference_*``), else the change from the pre-event state."""
    versus = record.get(f"vs_reference_{figure}")
    return float(abs(versus if versus is not None else record[f"peak_delta_{figure}"]))


def judge(scenario: Scenario, loop: _RunLoop, rig: BenchRig, *, compared: bool) -> Judgement:
    """Every criterion of ``scenario`` against what the run did."""
    criteria = scenario.criteria
    results: list[dict[str, Any]] = []
    comparison: dict[str, Any] | None = None
    loop.recorder.flush()
    needs_signals = criteria.min_damping is not None or criteria.max_damping is not None
    if needs_signals or compared:
        table = read_signals(loop.recorder.folder.signals_path)
        t = np.asarray(table.column("t_s"))
        column = {"q": "q_dps", "p": "p_dps", "r": "r_dps"}[criteria.damping_signal]
        with_sas = measured_damping(scenario, t, np.asarray(table.column(column)))
        zeta = with_sas.zeta if with_sas is not None else None
        why = _why_no_damping(scenario, float(t[-1]) if t.size else 0.0)
        if criteria.min_damping is not None:
            results.append(_criterion("min_damping", zeta, criteria.min_damping, False, why))
        if criteria.max_damping is not None:
            results.append(_criterion("max_damping", zeta, criteria.max_damping, True, why))
        if compared:
            without = measured_damping(scenario, t, np.asarray(table.column(f"{column}_nosas")))
            comparison = {
                "label": "without SAS",
                "metrics": {
                    "damping_signal": criteria.damping_signal,
                    "zeta_with_sas": zeta,
                    "wn_with_sas_rad_s": None if with_sas is None else with_sas.wn_rad_s,
                    "zeta_without_sas": None if without is None else without.zeta,
                    "wn_without_sas_rad_s": None if without is None else without.wn_rad_s,
                },
                "series": {},
            }
    results.extend(_rotor_criteria(scenario, loop))
    transients = loop.transients
    for name, figure, limit in (
        ("max_transient_surface_deg", "surface_deg", criteria.max_transient_surface_deg),
        ("max_transient_q_dps", "q_dps", criteria.max_transient_q_dps),
        ("max_transient_nz_g", "nz_g", criteria.max_transient_nz_g),
    ):
        if limit is not None:
            peak = max((transient_figure(record, figure) for record in transients), default=0.0)
            results.append(_criterion(name, peak, limit, upper=True))
    if criteria.max_detection_time_s is not None and scenario.faults:
        worst = max(detection_times(scenario, loop.events))
        results.append(
            _criterion("max_detection_time_s", worst, criteria.max_detection_time_s, upper=True)
        )
    results.extend(_timing_criteria(scenario, loop))
    if criteria.max_latency_p99_us is not None:
        worst_p99 = max(
            (rig.latency.stats(lane).p99_s * 1e6 for lane in rig.lanes), default=math.inf
        )
        results.append(
            _criterion("max_latency_p99_us", worst_p99, criteria.max_latency_p99_us, upper=True)
        )
    kinds = [event["kind"] for event in loop.events]
    for kind in criteria.expect_events:
        results.append(_criterion(f"expect_event:{kind}", float(kinds.count(kind)), 1, False))
    for kind in criteria.forbid_events:
        results.append(_criterion(f"forbid_event:{kind}", float(kinds.count(kind)), 0, True))
    verdict = "pass" if all(result["passed"] for result in results) else "fail"
    return Judgement(verdict, results, comparison)


def _rotor_criteria(scenario: Scenario, loop: _RunLoop) -> list[dict[str, Any]]:
    """The largest rotor harmonic in the recorded commands against its max and min limits."""
    criteria, rotor = scenario.criteria, scenario.ahrs.rotor
    limits = (
        ("max_rotor_harmonic_cmd_deg", criteria.max_rotor_harmonic_cmd_deg, True),
        ("min_rotor_harmonic_cmd_deg", criteria.min_rotor_harmonic_cmd_deg, False),
    )
    if all(limit is None for _, limit, _ in limits):
        return []
    from bench.runner.rotor_harmonics import COMMAND_COLUMNS, SETTLE_S, command_harmonics

    largest = None
    why = "not measurable: no [ahrs.rotor] in the scenario"
    if rotor is not None:
        table = read_signals(loop.recorder.folder.signals_path)
        t = np.asarray(table.column("t_s"))
        commands = {c: np.asarray(table.column(c)) for c in COMMAND_COLUMNS}
        inputs_end = max((i.start_s + (i.duration_s or 0.0) for i in scenario.inputs), default=0.0)
        amplitudes = command_harmonics(t, commands, rotor, inputs_end)
        values = [a for per in amplitudes.values() for a in per.values()]
        largest = max(values) if values else None
        why = (
            f"not measurable: the commands are measured from {inputs_end + SETTLE_S:g} s "
            "(1 s after the start and the last pilot input) and the run ended too soon"
        )
    return [
        _criterion(name, largest, limit, upper, why)
        for name, limit, upper in limits
        if limit is not None
    ]


def _timing_criteria(scenario: Scenario, loop: _RunLoop) -> list[dict[str, Any]]:
    """The overrun and lateness criteria; a real-time run naming none gets the defaults, and
    one that fell behind beyond recovery (``[timing] max_behind_s``) fails."""
    criteria = scenario.criteria
    timer = loop.timer
    cycles = max(loop.completed, 1)
    overruns = float(timer.overruns)
    fraction = criteria.max_overrun_fraction
    periods = criteria.max_lateness_periods
    named = criteria.max_overruns is not None or fraction is not None or periods is not None
    default_note = ""
    if loop.mode is RunMode.REALTIME and not named:
        fraction, periods = DEFAULT_MAX_OVERRUN_FRACTION, DEFAULT_MAX_LATENESS_PERIODS
        default_note = "the default of a real-time run that names no timing criterion; "
    busy = (
        f"{overruns:.0f} of {loop.completed} cycles ({overruns / cycles:.1%}) ended after "
        f"the next deadline, {timer.overruns_machine} of them the machine's (the "
        "process off the CPU or woken late), the others on the CPU past the deadline (too "
        "much work, or a CPU slowed by a busy host); on a busy or shared machine "
        "`hilbench bench --only lateness` shows how late an empty loop runs there"
    )
    results: list[dict[str, Any]] = []
    if criteria.max_overruns is not None:
        results.append(
            _criterion("max_overruns", overruns, criteria.max_overruns, upper=True, why_failed=busy)
        )
    if fraction is not None:
        results.append(
            _criterion(
                "max_overrun_fraction",
                overruns / cycles,
                fraction,
                upper=True,
                why_failed=default_note + busy,
            )
        )
    if periods is not None:
        late = timer.stats().max_us * 1e-6 / timer.period_s
        results.append(
            _criterion(
                "max_lateness_periods",
                late,
                periods,
                upper=True,
                why_failed=(
                    f"{default_note}a cycle started {late:.1f} periods late "
                    f"({late * timer.period_s * 1e3:.1f} ms): the run lost real time"
                ),
            )
        )
    if loop.fell_behind_s is not None:
        results.append(
            {
                "name": "kept_real_time",
                "value": loop.fell_behind_s,
                "limit": scenario.timing.max_behind_s,
                "passed": False,
                "note": (
                    f"stopped at t = {loop.completed * timer.period_s:.3f} s: a cycle started "
                    f"{loop.fell_behind_s:.3f} s late, beyond [timing] max_behind_s = "
                    f"{scenario.timing.max_behind_s:g} s; the host cannot hold this "
                    "scenario's rate (try --lockstep, a lower plant_hz, or "
                    '[timing] on_overload = "continue" to fly on)'
                ),
            }
        )
    return results
