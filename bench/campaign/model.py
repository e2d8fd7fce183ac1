"""The typed campaign: a base scenario, the axes that vary, how they combine, what to expect."""

from __future__ import annotations

from collections.abc import Mapping
from enum import StrEnum
from pathlib import Path
from typing import Any

import msgspec

from bench.campaign.dotted import get_path


class Method(StrEnum):
    """How the axes combine into runs."""

    GRID = "grid"
    RANDOM = "random"
    LATIN_HYPERCUBE = "latin_hypercube"


class Axis(msgspec.Struct, frozen=True):
    """One scenario key that varies, by dotted path.

    ``values`` are the discrete values: a list axis's own, or a range's with ``num`` or
    ``step``. A range without either (``values`` empty) is continuous over
    ``low``..``high``, which only sampled campaigns can draw from; ``integer`` rounds a draw.
    """

    path: str
    values: tuple[Any, ...] = ()
    low: float | None = None
    high: float | None = None
    integer: bool = False

    @property
    def continuous(self) -> bool:
        """Whether the axis is a range without discrete values."""
        return not self.values

    def at(self, u: float) -> Any:
        """The axis's value at ``u`` in [0, 1): a discrete value's bin, or the point of the
        continuous range (rounded for an integer axis)."""
        if self.values:
            return self.values[min(int(u * len(self.values)), len(self.values) - 1)]
        assert self.low is not None and self.high is not None
        value = self.low + u * (self.high - self.low)
        return round(value) if self.integer else value


class Combination(msgspec.Struct, frozen=True):
    """Full grid of the axes' values, or ``n`` seeded random or Latin-hypercube samples."""

    method: Method = Method.GRID
    n: int = 0
    seed: int = 0


class Condition(msgspec.Struct, frozen=True):
    """A test on one axis's value: equal to one of ``equals``, and/or within bounds."""

    path: str
    equals: tuple[Any, ...] = ()
    below: float | None = None
    above: float | None = None
    at_most: float | None = None
    at_least: float | None = None

    def holds(self, value: Any) -> bool:
        """Whether ``value`` passes every test given."""
        if self.equals and value not in self.equals:
            return False
        bounds = (self.below, self.above, self.at_most, self.at_least)
        if all(bound is None for bound in bounds):
            return True
        if isinstance(value, bool) or not isinstance(value, int | float):
            return False
        number = float(value)
        return (
            (self.below is None or number < self.below)
            and (self.above is None or number > self.above)
            and (self.at_most is None or number <= self.at_most)
            and (self.at_least is None or number >= self.at_least)
        )


class Expectation(msgspec.Struct, frozen=True):
    """What a run is expected to show; ``None`` is not judged.

    ``detected``: every scheduled fault's lane declared failed (``detected_within_s``: each
    within that time of its fault); ``no_events``: no failure, reversion or disengage event
    at all (a healthy run, for false alarms); ``verdict``: the scenario's own verdict.
    """

    verdict: str | None = None
    detected: bool | None = None
    detected_within_s: float | None = None
    no_events: bool | None = None

    def describe(self) -> str:
        """A short text for the rows and the report (``any`` when nothing is judged)."""
        parts: list[str] = []
        if self.detected is True:
            within = self.detected_within_s
            parts.append("detected" + ("" if within is None else f" within {within:g} s"))
        elif self.detected is False:
            parts.append("undetected")
        if self.no_events is True:
            parts.append("no event")
        elif self.no_events is False:
            parts.append("some event")
        if self.verdict is not None:
            parts.append(f"verdict {self.verdict}")
        return ", ".join(parts) or "any"


class ExpectCase(msgspec.Struct, frozen=True):
    """An expectation for the runs whose axes meet every condition."""

    conditions: tuple[Condition, ...]
    expectation: Expectation


class Expectations(msgspec.Struct, frozen=True):
    """The first matching case's expectation, else the default."""

    default: Expectation = msgspec.field(default_factory=Expectation)
    cases: tuple[ExpectCase, ...] = ()

    def for_run(self, scenario: Mapping[str, Any]) -> Expectation:
        """The expectation of a run, from its resolved scenario data."""
        for case in self.cases:
            if all(
                condition.holds(get_path(scenario, condition.path)) for condition in case.conditions
            ):
                return case.expectation
        return self.default


class Campaign(msgspec.Struct, frozen=True):
    """A validated campaign file."""

    name: str
    path: Path
    description: str
    scenario_path: Path
    settings: dict[str, Any]
    axes: tuple[Axis, ...]
    combination: Combination
    expectations: Expectations

    @property
    def axis_paths(self) -> tuple[str, ...]:
        """The varied keys, in file order."""
        return tuple(axis.path for axis in self.axes)
