"""Percentile statistics and histograms in the shapes summary.json holds."""

from __future__ import annotations

import numpy as np
import pytest

from bench.recording import PercentileStats, histogram


def test_percentiles_follow_linear_interpolation() -> None:
    # 1..100: the median sits halfway between 50 and 51; p99 is 99 + 0.01 of the way to 100.
    stats = PercentileStats.from_samples(np.arange(1.0, 101.0))
    assert stats.p50 == pytest.approx(50.5, abs=1e-12)
    assert stats.p99 == pytest.approx(99.01, abs=1e-12)
    assert stats.max == 100.0
    assert stats.n == 100
    assert stats.to_dict() == {"p50": stats.p50, "p99": stats.p99, "max": 100.0, "n": 100}


def test_non_finite_samples_are_left_out_and_empty_gives_none() -> None:
    stats = PercentileStats.from_samples([5.0, float("nan"), 7.0, float("inf")])
    assert (stats.p50, stats.max, stats.n) == (6.0, 7.0, 2)
    assert PercentileStats.from_samples([]).to_dict() == {
        "p50": None,
        "p99": None,
        "max": None,
        "n": 0,
    }


def test_histogram_counts_every_finite_sample() -> None:
    rng = np.random.default_rng(3)
    samples = np.concatenate([rng.gamma(2.0, 100.0, size=997), [np.nan, np.nan, np.inf]])
    hist = histogram(samples, bins=20)
    assert len(hist["bin_edges_us"]) == len(hist["counts"]) + 1 == 21
    assert sum(hist["counts"]) == 997
    finite = samples[np.isfinite(samples)]
    assert hist["bin_edges_us"][0] == finite.min()
    assert hist["bin_edges_us"][-1] == finite.max()
    assert histogram([], bins=5) == {"bin_edges_us": [], "counts": []}
    with pytest.raises(ValueError, match="bins"):
        histogram([1.0], bins=0)


def test_histogram_of_values_equal_but_for_rounding() -> None:
    # a lockstep run's latencies: one value, give or take the last bits of its float
    samples = [4000.0, 4000.0 + 1e-12, 4000.0 - 5e-13, 4000.0]
    hist = histogram(samples, bins=50)
    assert sum(hist["counts"]) == 4 and len(hist["counts"]) == 50
    assert hist["bin_edges_us"][0] == pytest.approx(3999.5)
    assert hist["bin_edges_us"][-1] == pytest.approx(4000.5)
    spread = histogram([10.0, 10.5], bins=5)  # a real spread keeps its own range
    assert (spread["bin_edges_us"][0], spread["bin_edges_us"][-1]) == (10.0, 10.5)
