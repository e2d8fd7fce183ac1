"""What lanes and the bench exchange besides CAN frames: voted rates in a lane's health report
(finite numbers or None) and SAS parameter changes (a name and a finite value); nothing else
gets in. An external FCC takes no parameter changes from the bench."""

from __future__ import annotations

import math

import pytest

from bench.errors import FccConfigError
from bench.lanes.lane_sets import ExternalLaneSet
from bench.lanes.parameters import ParameterMessageError, decode_change, encode_change
from bench.lanes.report_codec import ReportDecodeError, voted_from_dict
from bench.paths import configs_dir
from links.can.idmap import load_id_map
from plant.aircraft import load_aircraft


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


def test_parameter_messages_must_name_a_finite_value() -> None:
    assert decode_change(encode_change("SAS_Q_GAIN1", 0.25)) == ("SAS_Q_GAIN1", 0.25)
    for bad in (b"[1]", b'{"name": "SAS_Q_GAIN1"}', b'{"name": "", "value": 1}', b"\xff"):
        with pytest.raises(ParameterMessageError, match="parameter"):
            decode_change(bad)
    with pytest.raises(ParameterMessageError, match="not a finite number"):
        decode_change(b'{"name": "SAS_Q_GAIN1", "value": true}')


def test_an_external_fcc_refuses_parameter_changes() -> None:
    id_map = load_id_map(configs_dir() / "can" / "canaerospace.toml")
    aircraft = load_aircraft("combat_book", configs_dir() / "aircraft")
    lanes = ExternalLaneSet.create(("A",), id_map, aircraft, lambda _lane, _frame: None)
    with pytest.raises(FccConfigError, match="external"):
        lanes.set_parameter("SAS_Q_GAIN1", 0.2)
