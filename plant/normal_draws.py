"""Standard normal numbers from one seeded generator, drawn a block at a time.

numpy's ``Generator`` draws its numbers one after another from its bit stream, so a block of
a thousand holds exactly the numbers that a hundred calls for ten would have given, in the
same order. Taking them from the block costs a tenth of a numpy call each time (the AHRS
lanes draw ten per sample, three lanes at 200 Hz).
"""

from __future__ import annotations

import numpy as np

BLOCK = 1000
"""Numbers drawn from the generator at a time."""


class NormalDraws:
    """The standard normal sequence of ``rng``, handed out ``take(n)`` at a time."""

    def __init__(self, rng: np.random.Generator) -> None:
        self._rng = rng
        self._block: list[float] = []
        self._next = 0

    def take(self, count: int) -> list[float]:
        """The next ``count`` numbers of the sequence."""
        start = self._next
        end = start + count
        if end > len(self._block):
            missing = end - len(self._block)
            self._block = (
                self._block[start:] + self._rng.standard_normal(max(BLOCK, missing)).tolist()
            )
            start, end = 0, count
        self._next = end
        return self._block[start:end]
