"""Percentile statistics and histograms of timing samples, in the shapes ``summary.json`` holds."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TypedDict

import msgspec
import numpy as np
from numpy.typing import NDArray

from links.percentiles import p50_p99_max

DEFAULT_HISTOGRAM_BINS = 50

Samples = Sequence[float] | NDArray[np.floating]


class PercentileDict(TypedDict):
    """``{p50, p99, max, n}`` as in ``timing.lateness_us`` and ``latency_us.<LINK>``."""

    p50: float | None
    p99: float | None
    max: float | None
    n: int


class HistogramDict(TypedDict):
    """One link of ``latency_hist``: one more edge than counts (both empty when no data)."""

    bin_edges_us: list[float]
    counts: list[int]


def _finite(values: Samples) -> NDArray[np.float64]:
    array = np.asarray(values, dtype=np.float64).ravel()
    finite: NDArray[np.float64] = array[np.isfinite(array)]
    return finite


class PercentileStats(msgspec.Struct, frozen=True):
    """p50, p99 and max of a set of samples (``None`` when there are none) and their count.

    Non-finite samples (a dropped or never-answered sample recorded as NaN) are left out.
    Percentiles use numpy's default linear interpolation.
    """

    p50: float | None
    p99: float | None
    max: float | None
    n: int

    @classmethod
    def from_samples(cls, values: Samples) -> PercentileStats:
        """Statistics of ``values`` (e.g. latencies or loop lateness in microseconds)."""
        finite = _finite(values)
        if finite.size == 0:
            return cls(p50=None, p99=None, max=None, n=0)
        p50, p99, peak = p50_p99_max(finite)
        return cls(p50=p50, p99=p99, max=peak, n=int(finite.size))

    def to_dict(self) -> PercentileDict:
        """The ``{p50, p99, max, n}`` dict for ``summary.json``."""
        return PercentileDict(p50=self.p50, p99=self.p99, max=self.max, n=self.n)


_TOO_NARROW = 1e-9
"""A histogram's range narrower than this, relative to its values, is treated as one value."""


def histogram(values: Samples, bins: int = DEFAULT_HISTOGRAM_BINS) -> HistogramDict:
    """Equal-width histogram of the finite ``values`` for ``summary.json``'s ``latency_hist``."""
    if bins < 1:
        raise ValueError(f"bins must be at least 1, got {bins}")
    finite = _finite(values)
    if finite.size == 0:
        return HistogramDict(bin_edges_us=[], counts=[])
    low, high = float(finite.min()), float(finite.max())
    if high - low <= _TOO_NARROW * max(1.0, abs(high)):
        # equal but for rounding (a lockstep run's latencies): numpy cannot split so narrow a
        # range into ``bins`` distinct edges, so centre a 1 us range on it, as for equal values
        low, high = low - 0.5, high + 0.5
    counts, edges = np.histogram(finite, bins=bins, range=(low, high))
    return HistogramDict(
        bin_edges_us=[float(edge) for edge in edges], counts=[int(count) for count in counts]
    )
