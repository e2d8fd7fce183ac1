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
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

from bench.fcc.config import SENSOR_SIGNALS, SURFACE_AXES, MonitorConfig, OutputMonitorConfig
from bench.fcc.voting import VoteResult, vote
from plant.state import Surfaces


@dataclass(frozen=True, slots=True)
class Miscompare:
    """A lane currently miscomparing: on which signal and for how many consecutive steps."""

    lane: str
    signal: str
    count: int


@dataclass(frozen=True, slots=True)
class Failure:
    """A confirmed, isolated lane failure."""

    lane: str
    signal: str
    reason: str


@dataclass(frozen=True, slots=True)
class Disagreement:
    """A confirmed disagreement that cannot be isolated (two lanes, or the actuator)."""

    lanes: tuple[str, ...]
    signal: str
    reason: str


@dataclass(frozen=True, slots=True)
class MonitorReport:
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


@dataclass(slots=True)
class _Counters:
    """Consecutive-miscompare counters keyed by (lane or pair, signal)."""

    counts: dict[tuple[str, str], int] = field(default_factory=dict)

    def tick(self, key: tuple[str, str], miscompare: bool) -> int:
        count = self.counts.get(key, 0) + 1 if miscompare else 0
        self.counts[key] = count
        return count


class _CrossCompare:
    """The shared voting-and-counting core of both monitors."""

    def __init__(self, lanes: Iterable[str], persistence: int) -> None:
        self.lanes = tuple(lanes)
        self.persistence = persistence
        self.failed: set[str] = set()
        self.disagreements: list[Disagreement] = []
        self._counters = _Counters()
        self._missing_keys: dict[str, str] = {}

    def begin(self) -> None:
        """Start a step: disagreements are judged afresh."""
        self.disagreements = []

    def compare(
        self,
        signal: str,
        values: Mapping[str, float | None],
        threshold: float,
        suspects: list[Miscompare],
        failures: list[Failure],
    ) -> VoteResult:
        """Vote ``signal`` over the unfailed lanes and count this step's miscompares."""
        failed = self.failed
        result = vote(signal, values, frozenset(failed))
        counts = self._counters.counts
        missing_key = self._missing_keys.get(signal)
        if missing_key is None:
            missing_key = self._missing_keys[signal] = f"{signal}:missing"
        present: list[str] = []
        for lane in [lane for lane in self.lanes if lane not in failed]:
            key = (lane, missing_key)
            if values.get(lane) is None:
                count = counts[key] = counts.get(key, 0) + 1
                self._judge(lane, signal, count, "no data", suspects, failures)
            else:
                counts[key] = 0
                present.append(lane)
        tick = self._counters.tick
        voted = result.voted
        if len(present) >= 3 and voted is not None:
            for lane in present:
                value = values[lane]
                assert value is not None
                count = tick((lane, signal), abs(value - voted) > threshold)
                if count:
                    reason = f"differs from the voted value by more than {threshold:.4g}"
                    self._judge(lane, signal, count, reason, suspects, failures)
        elif len(present) == 2:
            first, second = present
            a, b = values[first], values[second]
            assert a is not None and b is not None
            key = (f"{first}/{second}", signal)
            count = self._counters.tick(key, abs(a - b) > threshold)
            if count:
                suspects.extend(Miscompare(lane, signal, count) for lane in present)
            if count >= self.persistence:
                self.disagreements.append(
                    Disagreement(
                        (first, second),
                        signal,
                        f"lanes {first} and {second} disagree by more than {threshold:.4g} "
                        f"for {count} consecutive steps",
                    )
                )
        return result

    def _judge(
        self,
        lane: str,
        signal: str,
        count: int,
        reason: str,
        suspects: list[Miscompare],
        failures: list[Failure],
    ) -> None:
        if count == 0 or lane in self.failed:
            return
        if count >= self.persistence:
            self.failed.add(lane)
            failures.append(Failure(lane, signal, f"{reason} for {count} consecutive steps"))
        else:
            suspects.append(Miscompare(lane, signal, count))

    def report(self, suspects: list[Miscompare], failures: list[Failure]) -> MonitorReport:
        return MonitorReport(
            tuple(s for s in suspects if s.lane not in self.failed),
            tuple(failures),
            frozenset(self.failed),
            tuple(self.disagreements),
        )


class SensorMonitor:
    """Votes and monitors the body rates of one lane group's AHRS samples (inside a lane).

    Lanes it isolates are excluded from its later votes; after one isolation in a triplex the
    remaining two are averaged and compared pairwise.
    """

    def __init__(self, lanes: Iterable[str], config: MonitorConfig) -> None:
        self.config = config
        self._core = _CrossCompare(lanes, config.persistence)

    @property
    def lanes(self) -> tuple[str, ...]:
        """The sensor lanes this monitor sees."""
        return self._core.lanes

    def update(
        self, values: Mapping[str, Mapping[str, float | None]]
    ) -> tuple[dict[str, VoteResult], MonitorReport]:
        """``values[signal][lane]``: vote every signal and report this step's verdicts."""
        suspects: list[Miscompare] = []
        failures: list[Failure] = []
        self._core.begin()
        votes = {
            signal: self._core.compare(
                signal,
                values[signal],
                self.config.thresholds_rad_s[signal],
                suspects,
                failures,
            )
            for signal in SENSOR_SIGNALS
        }
        return votes, self._core.report(suspects, failures)


class OutputMonitor:
    """Compares the lane commands with each other and the surface with a model of the PCU.

    Commands are compared inside each lane group (``Architecture.groups``: the three lanes
    of a triplex, the two of a duplex, each pair of a dual-dual on its own, since the pairs
    vote different sensors).

    The model is a first-order lag (``actuator_tau_s``) fed with the mechanism's demand,
    discretised exactly for each step; a measured surface that departs from it by more than
    ``actuator_threshold_rad`` for ``persistence`` steps is a confirmed disagreement of the
    actuator (it cannot be pinned on one lane).
    """

    def __init__(self, groups: Iterable[Iterable[str]], config: OutputMonitorConfig) -> None:
        self.config = config
        self._groups = [_CrossCompare(group, config.persistence) for group in groups]
        self._model: Surfaces | None = None
        self._actuator_count = 0

    def exclude(self, lanes: Iterable[str]) -> None:
        """Stop comparing lanes already failed by another monitor."""
        names = set(lanes)
        for group in self._groups:
            group.failed.update(names & set(group.lanes))

    def update(self, commands: Mapping[str, Surfaces | None]) -> MonitorReport:
        """Cross-compare this step's lane commands (``None`` or absent: nothing was sent)."""
        suspects: list[Miscompare] = []
        failures: list[Failure] = []
        failed: set[str] = set()
        disagreements: list[Disagreement] = []
        for group in self._groups:
            group.begin()
            for axis in SURFACE_AXES:
                values = {
                    lane: None
                    if (command := commands.get(lane)) is None
                    else getattr(command, f"{axis}_rad")
                    for lane in group.lanes
                }
                group.compare(axis, values, self.config.command_threshold_rad, suspects, failures)
            failed |= group.failed
            disagreements += group.disagreements
        return MonitorReport(
            tuple(s for s in suspects if s.lane not in failed),
            tuple(failures),
            frozenset(failed),
            tuple(disagreements),
        )

    def check_actuator(
        self, demand: Surfaces, measured: Surfaces, dt_s: float
    ) -> Disagreement | None:
        """Compare ``measured`` with the model, then advance the model ``dt_s`` with ``demand``.

        Call once per step with that step's measured surface and the demand computed in it.
        """
        if self._model is None:
            self._model = measured
        worst_axis, worst = "", 0.0
        for axis in SURFACE_AXES:
            error = abs(getattr(measured, f"{axis}_rad") - getattr(self._model, f"{axis}_rad"))
            if error > worst:
                worst_axis, worst = axis, error
        self._actuator_count = (
            self._actuator_count + 1 if worst > self.config.actuator_threshold_rad else 0
        )
        tau = self.config.actuator_tau_s
        blend = 1.0 if tau == 0.0 else -math.expm1(-dt_s / tau)
        self._model = Surfaces(
            *(
                getattr(self._model, f"{axis}_rad")
                + blend * (getattr(demand, f"{axis}_rad") - getattr(self._model, f"{axis}_rad"))
                for axis in SURFACE_AXES
            )
        )
        if self._actuator_count >= self.config.persistence:
            return Disagreement(
                (),
                worst_axis,
                f"surface departs from the actuator model by {worst:.4g} rad "
                f"for {self._actuator_count} consecutive steps",
            )
        return None
