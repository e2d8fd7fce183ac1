"""The voted rates in a lane's health report: finite numbers or None, nothing else gets in."""

from __future__ import annotations

import math

import pytest

from bench.lanes.report_codec import ReportDecodeError, voted_from_dict


def test_voted_rates_round_trip_with_a_missing_vote() -> None:
    assert voted_from_dict({"p": 0.01, "q": None, "r": -2}) == {"p": 0.01, "q": None, "r": -2.0}


@pytest.mark.parametrize(
    "data",
    [
        {"p": 0.0, "q": 0.0},
        {"p": 0.0, "q": 0.0, "r": 0.0, "x": 0.0},
        {"p": math.nan, "q": 0.0, "r": 0.0},
        {"p": math.inf, "q": 0.0, "r": 0.0},
        {"p": "0.1", "q": 0.0, "r": 0.0},
        {"p": True, "q": 0.0, "r": 0.0},
        [0.0, 0.0, 0.0],
        None,
    ],
)
def test_malformed_voted_rates_are_refused_naming_them(data: object) -> None:
    with pytest.raises(ReportDecodeError, match="voted rate"):
        voted_from_dict(data)
