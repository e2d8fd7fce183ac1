"""Cross-lane monitors with a threshold and a persistence count.

A miscompare is one step on which a lane's value differs by more than the threshold from the
voted value (three or more lanes: odd man out) or from the other lane (two lanes: the pair
disagrees, and nobody can tell which is wrong), or on which the lane's value is missing
(resolvable: the silent lane is the failed one). A failure is declared only after
``persistence`` consecutive miscompares; one good step resets the count.

``SensorMonitor`` runs inside each FCC lane over the sensors of its group; ``OutputMonitor``
runs in the redundancy manager over the lane commands and the actuator position.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from collections.abc import Set as AbstractSet
from operator import attrgetter

import msgspec

from bench.fcc.config import (
    COLLECTIVE_AXES,
    SENSOR_SIGNALS,
    SURFACE_AXES,
    MonitorConfig,
    OutputMonitorConfig,
)
from bench.fcc.voting import VoteResult, usable, vote_result, voted_value
from plant.state import Surfaces


class Miscompare(msgspec.Struct, frozen=True):
    """A lane currently miscomparing: on which signal and for how many consecutive steps."""

    lane: str
    signal: str
    count: int


class Failure(msgspec.Struct, frozen=True):
    """A confirmed, isolated lane failure."""

    lane: str
    signal: str
    reason: str


class Disagreement(msgspec.Struct, frozen=True):
    """A confirmed disagreement that cannot be isolated (two lanes, or the actuator)."""

    lanes: tuple[str, ...]
    signal: str
    reason: str


class MonitorReport(msgspec.Struct, frozen=True):
    """What a monitor concluded at one step.

    ``suspects``: lanes miscomparing now (not yet confirmed); ``failures``: failures confirmed
    at this step; ``failed``: every lane isolated so far; ``disagreements``: unresolvable
    disagreements confirmed and still present at this step (they clear when the lanes agree
    again, so a re-engaged SAS is not tripped by a disagreement that has gone).
    """

    suspects: tuple[Miscompare, ...] = ()
    failures: tuple[Failure, ...] = ()
    failed: frozenset[str] = frozenset()
    disagreements: tuple[Disagreement, ...] = ()


class _SignalCounters:
    """One signal's threshold, its texts and its consecutive-miscompare counters.

    Counters persist across steps: a lane's deviation count is left as it is on a step it is
    not compared (fewer than three lanes present), as is a pair's on a step it is not a pair.
    ``missing`` and ``deviating`` hold only the counts that are not zero.
    """

    __slots__ = ("deviating", "deviation_reason", "missing", "pairs", "threshold", "threshold_text")

    def __init__(self, threshold: float) -> None:
        self.threshold = threshold
        self.threshold_text = f"{threshold:.4g}"
        self.deviation_reason = f"differs from the voted value by more than {self.threshold_text}"
        self.missing: dict[str, int] = {}
        self.deviating: dict[str, int] = {}
        self.pairs: dict[tuple[str, str], int] = {}


class _CrossCompare:
    """The shared counting core of both monitors over a fixed set of signals.

    ``active`` holds the lanes not failed, in order (kept up to date, as every step needs it);
    lanes fail through ``_fail`` only, which also drops the shared report of a quiet step.
    """

    __slots__ = ("_quiet", "_signals", "active", "disagreements", "failed", "lanes", "persistence")

    def __init__(
        self, lanes: Iterable[str], persistence: int, thresholds: Mapping[str, float]
    ) -> None:
        self.lanes = tuple(lanes)
        self.persistence = persistence
        self.failed: set[str] = set()
        self.active = self.lanes
        self.disagreements: list[Disagreement] = []
        self._signals = {
            signal: _SignalCounters(threshold) for signal, threshold in thresholds.items()
        }
        self._quiet: MonitorReport | None = None  # the report of a step without any verdict

    def begin(self) -> None:
        """Start a step: disagreements are judged afresh."""
        self.disagreements = []

    def exclude(self, lanes: AbstractSet[str]) -> None:
        """Stop comparing ``lanes`` (failed by another monitor)."""
        for lane in self.active:
            if lane in lanes:
                self._fail(lane)

    def compare(
        self,
        signal: str,
        values: Mapping[str, float | None],
        used: tuple[str, ...],
        numbers: list[float],
        voted: float | None,
        suspects: list[Miscompare],
        failures: list[Failure],
    ) -> None:
        """Count this step's miscompares of the unfailed lanes on ``signal``.

        ``used`` and ``numbers`` are what ``usable(values, self.failed)`` gave, ``voted`` their
        vote (all taken before this call).
        """
        counters = self._signals[signal]
        missing = counters.missing
        present: Sequence[str]
        readings: Sequence[float]
        if used == self.active:  # every unfailed lane took part: none is missing
            present, readings = used, numbers
            if missing:
                missing.clear()
        else:
            present, readings = [], []
            for lane in self.active:
                value = values.get(lane)
                if value is None:
                    count = missing[lane] = missing.get(lane, 0) + 1
                    self._judge(lane, signal, count, "no data", suspects, failures)
                else:
                    missing.pop(lane, None)
                    present.append(lane)
                    readings.append(value)
        threshold = counters.threshold
        if len(present) >= 3 and voted is not None:
            deviating = counters.deviating
            for lane, value in zip(present, readings, strict=True):
                if abs(value - voted) > threshold:
                    count = deviating[lane] = deviating.get(lane, 0) + 1
                    self._judge(lane, signal, count, counters.deviation_reason, suspects, failures)
                elif deviating:
                    deviating.pop(lane, None)
        elif len(present) == 2:
            first, second = pair = (present[0], present[1])
            pairs = counters.pairs
            count = pairs[pair] = (
                pairs.get(pair, 0) + 1 if abs(readings[0] - readings[1]) > threshold else 0
            )
            if count:
                suspects.append(Miscompare(first, signal, count))
                suspects.append(Miscompare(second, signal, count))
            if count >= self.persistence:
                self.disagreements.append(
                    Disagreement(
                        pair,
                        signal,
                        f"lanes {first} and {second} disagree by more than "
                        f"{counters.threshold_text} for {count} consecutive steps",
                    )
                )

    def _judge(
        self,
        lane: str,
        signal: str,
        count: int,
        reason: str,
        suspects: list[Miscompare],
        failures: list[Failure],
    ) -> None:
        if count >= self.persistence:
            self._fail(lane)
            failures.append(Failure(lane, signal, f"{reason} for {count} consecutive steps"))
        else:
            suspects.append(Miscompare(lane, signal, count))

    def _fail(self, lane: str) -> None:
        self.failed.add(lane)
        self.active = tuple(name for name in self.lanes if name not in self.failed)
        self._quiet = None

    def report(self, suspects: list[Miscompare], failures: list[Failure]) -> MonitorReport:
        """This step's report; a step without any verdict shares one report object."""
        if not (suspects or failures or self.disagreements):
            if self._quiet is None:
                self._quiet = MonitorReport(failed=frozenset(self.failed))
            return self._quiet
        return MonitorReport(
            tuple(s for s in suspects if s.lane not in self.failed),
            tuple(failures),
            frozenset(self.failed),
            tuple(self.disagreements),
        )


class SensorMonitor:
    """Votes and monitors the body rates of one lane group's AHRS samples (inside a lane),
    and with ``nz=True`` the normal load factor too (signal ``"nz"``, g).

    Lanes it isolates are excluded from its later votes; after one isolation in a triplex the
    remaining two are averaged and compared pairwise.
    """

    def __init__(self, lanes: Iterable[str], config: MonitorConfig, *, nz: bool = False) -> None:
        self.config = config
        thresholds = {signal: config.thresholds_rad_s[signal] for signal in SENSOR_SIGNALS}
        if nz:
            thresholds["nz"] = config.nz_threshold_g
        self.signals = tuple(thresholds)
        self._core = _CrossCompare(lanes, config.persistence, thresholds)

    @property
    def lanes(self) -> tuple[str, ...]:
        """The sensor lanes this monitor sees."""
        return self._core.lanes

    def update(
        self, values: Mapping[str, Mapping[str, float | None]]
    ) -> tuple[dict[str, VoteResult], MonitorReport]:
        """``values[signal][lane]``: vote every signal (``signals``) and report this step's
        verdicts."""
        suspects: list[Miscompare] = []
        failures: list[Failure] = []
        core = self._core
        core.begin()
        votes: dict[str, VoteResult] = {}
        for signal in self.signals:
            signal_values = values[signal]
            used, numbers = usable(signal_values, core.failed)
            result = votes[signal] = vote_result(signal, signal_values, used, numbers)
            core.compare(signal, signal_values, used, numbers, result.voted, suspects, failures)
        return votes, core.report(suspects, failures)


def _read_axes(axes: tuple[str, ...]) -> tuple[tuple[str, attrgetter[float]], ...]:
    """Each compared axis with the getter of its angle from a ``Surfaces``."""
    return tuple((axis, attrgetter(f"{axis}_rad")) for axis in axes)


class OutputMonitor:
    """Compares the lane commands with each other and the surface with a model of the PCU.

    Commands are compared inside each lane group (``Architecture.groups``: the three lanes
    of a triplex, the two of a duplex, each pair of a dual-dual on its own, since the pairs
    vote different sensors).

    The model is a first-order lag (``actuator_tau_s``) fed with the mechanism's demand,
    discretised exactly for each step; a measured surface that departs from it by more than
    ``actuator_threshold_rad`` for ``persistence`` steps is a confirmed disagreement of the
    actuator (it cannot be pinned on one lane).

    With ``collective=True`` the collective axis is compared and modelled like the others.
    """

    def __init__(
        self,
        groups: Iterable[Iterable[str]],
        config: OutputMonitorConfig,
        *,
        collective: bool = False,
    ) -> None:
        self.config = config
        self.axes = COLLECTIVE_AXES if collective else SURFACE_AXES
        self._collective = collective
        self._read_axis = _read_axes(self.axes)
        thresholds = dict.fromkeys(self.axes, config.command_threshold_rad)
        self._groups = [_CrossCompare(group, config.persistence, thresholds) for group in groups]
        self._quiet: MonitorReport | None = None  # the report of a step without any verdict
        self._model: tuple[float, ...] | None = None  # (eta, xi, zeta[, collective]) rad
        self._actuator_count = 0

    def exclude(self, lanes: Iterable[str]) -> None:
        """Stop comparing lanes already failed by another monitor."""
        names = set(lanes)
        for group in self._groups:
            group.exclude(names)
        self._quiet = None

    def update(self, commands: Mapping[str, Surfaces | None]) -> MonitorReport:
        """Cross-compare this step's lane commands (``None`` or absent: nothing was sent)."""
        suspects: list[Miscompare] = []
        failures: list[Failure] = []
        disagreements: list[Disagreement] = []
        for group in self._groups:
            group.begin()
            for axis, read in self._read_axis:
                values: dict[str, float | None] = {
                    lane: None if (command := commands.get(lane)) is None else read(command)
                    for lane in group.active
                }
                used, numbers = usable(values, group.failed)
                voted = voted_value(numbers) if numbers else None
                group.compare(axis, values, used, numbers, voted, suspects, failures)
            disagreements += group.disagreements
        if not (suspects or failures or disagreements):
            if self._quiet is None:
                self._quiet = MonitorReport(failed=self._failed())
            return self._quiet
        self._quiet = None
        failed = self._failed()
        return MonitorReport(
            tuple(s for s in suspects if s.lane not in failed),
            tuple(failures),
            failed,
            tuple(disagreements),
        )

    def _failed(self) -> frozenset[str]:
        return frozenset().union(*(group.failed for group in self._groups))

    def check_actuator(
        self, demand: Surfaces, measured: Surfaces, dt_s: float
    ) -> Disagreement | None:
        """Compare ``measured`` with the model, then advance the model ``dt_s`` with ``demand``.

        Call once per step with that step's measured surface and the demand computed in it.
        """
        now: tuple[float, ...] = (measured.eta_rad, measured.xi_rad, measured.zeta_rad)
        collective = self._collective
        if collective:
            now = (*now, measured.collective_rad)
        model = now if self._model is None else self._model
        worst_axis, worst = "", 0.0
        for axis, value, modelled in zip(self.axes, now, model, strict=True):
            error = abs(value - modelled)
            if error > worst:
                worst_axis, worst = axis, error
        self._actuator_count = (
            self._actuator_count + 1 if worst > self.config.actuator_threshold_rad else 0
        )
        tau = self.config.actuator_tau_s
        blend = 1.0 if tau == 0.0 else -math.expm1(-dt_s / tau)
        eta, xi, zeta = model[:3]
        self._model = (
            eta + blend * (demand.eta_rad - eta),
            xi + blend * (demand.xi_rad - xi),
            zeta + blend * (demand.zeta_rad - zeta),
        )
        if collective:
            self._model += (model[3] + blend * (demand.collective_rad - model[3]),)
        if self._actuator_count >= self.config.persistence:
            return Disagreement(
                (),
                worst_axis,
                f"surface departs from the actuator model by {worst:.4g} rad "
                f"for {self._actuator_count} consecutive steps",
            )
        return None
