"""p50, p99 and max from one sort: what the live monitors and the run summaries report.

``np.percentile`` spends most of its time in Python-level bookkeeping: about 40 us for a
window of a thousand values when its code is hot, 300-400 us when it runs once every hundred
1 kHz cycles, as a monitor tick does, and its code and data have left the caches by then;
that alone made real-time cycles overrun. One ``np.sort`` and two interpolations give the
same numbers (numpy's default, linear, method) for about a third of that.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt


def p50_p99_max(values: npt.ArrayLike) -> tuple[float, float, float]:
    """The median, 99th percentile and maximum of ``values`` (finite, at least one), equal to
    ``np.percentile(values, [50, 99])`` and ``np.max(values)``."""
    ordered = np.sort(np.asarray(values, dtype=np.float64), axis=None)
    if ordered.size == 0:
        raise ValueError("percentiles of no values")
    return _linear(ordered, 50.0), _linear(ordered, 99.0), float(ordered[-1])


def _linear(ordered: npt.NDArray[np.float64], percent: float) -> float:
    """numpy's ``linear`` percentile of sorted ``ordered``, computed the way numpy does it."""
    position = percent / 100.0 * (ordered.size - 1)
    below = int(position)
    above = min(below + 1, ordered.size - 1)
    fraction = position - below
    low, high = float(ordered[below]), float(ordered[above])
    step = high - low
    # numpy interpolates from the nearer end, which keeps the result within [low, high]
    return low + step * fraction if fraction < 0.5 else high - step * (1.0 - fraction)
