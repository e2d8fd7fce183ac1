"""A campaign expanded into its runs, each resolved and checked before any is started.

Every run's scenario is the base scenario's data with the campaign's ``[set]`` keys and the
run's axis values set, then made self-contained (:func:`self_contained`: lockstep, lanes on
in-process buses, no MAVLink, zenoh, Foxglove server, MCAP, CAN log writer or no-SAS shadow
process), so two runs on one machine never share a port, a bus or a file. Each is validated
by the scenario loader and :func:`bench.run_description.describe` here, so a bad value is
exit 2 naming the campaign file and the axis before anything runs. A run's key is a hash of
that resolved scenario and its aircraft file's text (``--resume`` skips runs whose key is
done).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import msgspec

from bench.campaign.dotted import DottedPathError, with_values
from bench.campaign.errors import CampaignError
from bench.campaign.model import Campaign, Expectation, Method
from bench.errors import BenchError, ScenarioError
from bench.paths import configs_dir
from plant.aircraft import resolve_aircraft_path
from plant.errors import AircraftConfigError

SELF_CONTAINED: dict[str, Any] = {
    "mode": "lockstep",
    "compare_without_sas": False,
    "links.can.interface": "inprocess",
    "links.can.channels": {},
    "links.can.options": {},
    "links.can.lane_options": {},
    "links.can.log_formats": [],
    "links.mavlink.enabled": False,
    "links.mavlink.hil_enabled": False,
    "links.zenoh.enabled": False,
    "links.foxglove.enabled": False,
    "recording.mcap": False,
}
"""What every campaign run is, whatever its scenario says (see the module docstring)."""


class RunJob(msgspec.Struct, frozen=True):
    """One run as a Dask task carries it: texts and values, no paths of the client's.

    ``values`` are every key set on the base scenario (``[set]``, the axes, then
    :data:`SELF_CONTAINED`), in order; ``axes`` the run's axis values alone.
    """

    index: int
    run_id: str
    axes: dict[str, Any]
    values: dict[str, Any]
    scenario_name: str
    scenario_text: str
    aircraft_text: str
    expectation: Expectation
    keep_folder: bool

    def scenario_data(self) -> dict[str, Any]:
        """The run's resolved scenario as data (what the run key hashes)."""
        return with_values(tomllib.loads(self.scenario_text), self.values)


class CampaignPlan(msgspec.Struct, frozen=True):
    """The campaign and its runs in order."""

    campaign: Campaign
    jobs: tuple[RunJob, ...]


def self_contained(data: Mapping[str, Any]) -> dict[str, Any]:
    """``data`` with :data:`SELF_CONTAINED` set."""
    return with_values(data, SELF_CONTAINED)


def axis_points(campaign: Campaign) -> list[dict[str, Any]]:
    """Every run's axis values: the full grid, or ``n`` seeded random or Latin-hypercube
    samples (a discrete axis's values are equal bins of [0, 1))."""
    axes = campaign.axes
    combination = campaign.combination
    if combination.method is Method.GRID:
        return [
            dict(zip(campaign.axis_paths, combo, strict=True))
            for combo in itertools.product(*(axis.values for axis in axes))
        ]
    if combination.method is Method.RANDOM:
        import numpy as np

        unit = np.random.default_rng(combination.seed).random((combination.n, len(axes)))
    else:
        from scipy.stats import qmc

        unit = qmc.LatinHypercube(d=len(axes), rng=combination.seed).random(combination.n)
    return [
        {axis.path: _plain(axis.at(float(u))) for axis, u in zip(axes, row, strict=True)}
        for row in unit
    ]


def _plain(value: Any) -> Any:
    """A TOML- and JSON-ready value (no numpy scalars)."""
    return value.item() if hasattr(value, "item") else value


def plan_campaign(campaign: Campaign, *, keep_runs: bool = False) -> CampaignPlan:
    """Every run of ``campaign``, resolved and checked (``CampaignError`` naming the key)."""
    scenario_text = _read_text(campaign.scenario_path, campaign, "scenario")
    try:
        base = tomllib.loads(scenario_text)
    except tomllib.TOMLDecodeError as error:
        raise CampaignError(
            campaign.path, "scenario", f"{campaign.scenario_path}: {error}"
        ) from error
    _check_paths(campaign, base)
    aircraft_texts: dict[str, str] = {}
    jobs: list[RunJob] = []
    for index, axes in enumerate(axis_points(campaign)):
        values = {**campaign.settings, **axes, **SELF_CONTAINED}
        data = with_values(base, values)
        aircraft = str(data.get("aircraft", "combat_book"))
        if aircraft not in aircraft_texts:
            aircraft_texts[aircraft] = _aircraft_text(aircraft, campaign, axes)
        _check_run(campaign, index, axes, data)
        jobs.append(
            RunJob(
                index=index,
                run_id=run_key(data, aircraft_texts[aircraft]),
                axes=axes,
                values=values,
                scenario_name=str(data.get("name", campaign.scenario_path.stem)),
                scenario_text=scenario_text,
                aircraft_text=aircraft_texts[aircraft],
                expectation=campaign.expectations.for_run(data),
                keep_folder=keep_runs,
            )
        )
    return CampaignPlan(campaign, tuple(jobs))


def run_key(data: Mapping[str, Any], aircraft_text: str) -> str:
    """The hash of a resolved scenario and its aircraft (the ``--resume`` key)."""
    canonical = json.dumps(
        {"scenario": data, "aircraft": aircraft_text}, sort_keys=True, default=str
    )
    return hashlib.sha256(canonical.encode()).hexdigest()[:20]


def _read_text(path: Path, campaign: Campaign, key: str) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except OSError as error:
        raise CampaignError(campaign.path, key, f"cannot read {path}: {error.strerror}") from error


def _aircraft_text(aircraft: str, campaign: Campaign, axes: Mapping[str, Any]) -> str:
    """The text of the aircraft file a run flies (a shipped name or a path)."""
    path = resolve_aircraft_path(aircraft, configs_dir() / "aircraft")
    key = "axes.aircraft" if "aircraft" in axes else "scenario"
    return _read_text(path, campaign, key)


def _check_paths(campaign: Campaign, base: dict[str, Any]) -> None:
    """Every ``[set]`` key and axis path fits the base scenario's structure."""
    for section, paths in (("set", campaign.settings), ("axes", campaign.axis_paths)):
        for path in paths:
            try:
                with_values(base, {path: 0})
            except DottedPathError as error:
                raise CampaignError(campaign.path, f"{section}.{path}", str(error)) from None


def _check_run(
    campaign: Campaign, index: int, axes: Mapping[str, Any], data: dict[str, Any]
) -> None:
    """Resolve run ``index``'s scenario as its worker will; errors name the axis."""
    from bench.run_description import describe
    from bench.scenario.loader import scenario_from_data

    label = Path(f"{campaign.scenario_path}[run {index}]")
    try:
        describe(scenario_from_data(label, data))
    except (BenchError, AircraftConfigError) as error:
        key = _culprit(error, axes, campaign.settings)
        shown = ", ".join(f"{path} = {value!r}" for path, value in axes.items())
        raise CampaignError(campaign.path, key, f"run {index} ({shown}): {error}") from None


def _culprit(error: Exception, axes: Mapping[str, Any], settings: Mapping[str, Any]) -> str:
    """The campaign key a scenario error points at: the axis or ``[set]`` key whose path
    its key is (``faults[0].magnitude`` is ``faults.0.magnitude``) or lies under."""
    if isinstance(error, ScenarioError):
        dotted = error.key.replace("[", ".").replace("]", "")
        for section, paths in (("axes", axes), ("set", settings)):
            for path in paths:
                if dotted == path or dotted.startswith(f"{path}.") or path.startswith(dotted):
                    return f"{section}.{path}"
    text = str(error)  # the FCC and aircraft loaders name the key in their message
    for section, paths in (("axes", axes), ("set", settings)):
        for path in paths:
            if path.split(".")[-1] in text:
                return f"{section}.{path}"
    return "axes" if axes else "set"
