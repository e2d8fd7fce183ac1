"""Input voting of the lane sensor values: mid-value of three, average of two, one passes.

With four values (never used by the architectures here, but well defined) the mid-value is
the mean of the two middle values.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from collections.abc import Set as AbstractSet
from types import MappingProxyType

import msgspec

from plant.mechanism import mid_of_three, mid_value


class VoteResult(msgspec.Struct, frozen=True):
    """One signal's vote at one step.

    ``values`` holds every lane offered to the vote (``None`` for a missing sample),
    ``used`` the lanes that took part (present and not excluded), ``voted`` the result
    (``None`` when no lane was usable) and ``spread`` the max − min of the used values.
    """

    signal: str
    voted: float | None
    spread: float
    used: tuple[str, ...]
    values: Mapping[str, float | None]

    def to_dict(self) -> dict[str, object]:
        """JSON-ready form (for the monitor's ``vote/<signal>`` key)."""
        return {
            "signal": self.signal,
            "voted": self.voted,
            "spread": self.spread,
            "used": list(self.used),
            "values": dict(self.values),
        }


def vote(
    signal: str, values: Mapping[str, float | None], excluded: AbstractSet[str] = frozenset()
) -> VoteResult:
    """Vote ``signal`` over the lanes in ``values`` that are present and not ``excluded``."""
    used, numbers = usable(values, excluded)
    return vote_result(signal, values, used, numbers)


def usable(
    values: Mapping[str, float | None], excluded: AbstractSet[str] = frozenset()
) -> tuple[tuple[str, ...], list[float]]:
    """The lanes of ``values`` that take part in a vote (present, not ``excluded``) and their
    values, in the order of ``values``."""
    if None not in values.values() and excluded.isdisjoint(values):  # all of them
        return tuple(values), list(values.values())  # type: ignore[arg-type]  # no None
    used: list[str] = []
    numbers: list[float] = []
    for lane, value in values.items():
        if value is not None and lane not in excluded:
            used.append(lane)
            numbers.append(value)
    return tuple(used), numbers


def vote_result(
    signal: str, values: Mapping[str, float | None], used: tuple[str, ...], numbers: list[float]
) -> VoteResult:
    """The vote of ``signal`` from ``used`` and ``numbers``, as ``usable(values, ...)`` gave."""
    offered = MappingProxyType(dict(values))
    if len(numbers) == 3:  # the triplex case, without the builtins' overhead
        a, b, c = numbers
        high = b if b > a else a  # max() and min(): the same comparisons in the same order
        high = c if c > high else high
        low = b if b < a else a
        low = c if c < low else low
        return VoteResult(signal, mid_of_three(a, b, c), high - low, used, offered)
    if not numbers:
        return VoteResult(signal, None, 0.0, (), offered)
    return VoteResult(signal, voted_value(numbers), max(numbers) - min(numbers), used, offered)


def voted_value(numbers: Sequence[float]) -> float:
    """The vote of one or more values: mid-value of three or more (``mid_value``), average of
    two, the value of one."""
    count = len(numbers)
    if count == 3:
        return mid_of_three(*numbers)
    if count == 2:
        return 0.5 * (numbers[0] + numbers[1])
    return mid_value(numbers)
