"""Input voting of the lane sensor values: mid-value of three, average of two, one passes.

With four values (never used by the architectures here, but well defined) the mid-value is
the mean of the two middle values.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

from plant.mechanism import mid_value


@dataclass(frozen=True, slots=True)
class VoteResult:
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
    signal: str, values: Mapping[str, float | None], excluded: frozenset[str] = frozenset()
) -> VoteResult:
    """Vote ``signal`` over the lanes in ``values`` that are present and not ``excluded``."""
    used: list[str] = []
    numbers: list[float] = []
    for lane, value in values.items():
        if value is not None and lane not in excluded:
            used.append(lane)
            numbers.append(value)
    offered = MappingProxyType(dict(values))
    if not numbers:
        return VoteResult(signal, None, 0.0, (), offered)
    voted = mid_value(numbers) if len(numbers) != 2 else 0.5 * (numbers[0] + numbers[1])
    return VoteResult(signal, voted, max(numbers) - min(numbers), tuple(used), offered)
