"""The live monitors' percentiles equal numpy's default ones."""

from __future__ import annotations

import numpy as np
import pytest

from links.percentiles import p50_p99_max


@pytest.mark.parametrize("size", [1, 2, 3, 99, 100, 101, 200, 1000, 1001])
def test_p50_p99_max_equal_numpys_linear_percentiles(size: int) -> None:
    rng = np.random.default_rng(size)
    for values in (
        rng.exponential(300.0, size),  # latency-like: a long tail
        np.round(rng.normal(0.0, 2.0, size)),  # many equal values
        np.full(size, 7.25),
    ):
        p50, p99, peak = p50_p99_max(values.tolist())
        expected_p50, expected_p99 = np.percentile(values, [50.0, 99.0])
        assert (p50, p99, peak) == (float(expected_p50), float(expected_p99), values.max())


def test_no_values_is_an_error_not_a_nan() -> None:
    with pytest.raises(ValueError, match="no values"):
        p50_p99_max([])
